/* What the FMI 2.0 and FMI 3.0 launchers share (python_host.c). */
#ifndef HELI_PYTHON_HOST_H
#define HELI_PYTHON_HOST_H
#include <stddef.h>

/* Python running and pythonfmu's binary (<identifier>.pythonfmu.so beside ours) loaded,
 * once per process; load(handle, path, error, size) takes the FMI functions from it and
 * returns 0 with a message in error if one is missing. Returns the binary's handle, or
 * NULL with the reason in error. */
void *host_prepare(int (*load)(void *, const char *, char *, size_t), char *error,
                   size_t size);
/* A Python C API symbol, from the host's libpython or the one loaded (after prepare). */
void *host_python_symbol(const char *name);
/* Give the calling thread one Python thread state for its lifetime. */
void host_attach_thread(void);
/* Count the instances; the last one freed empties pythonfmu's interpreter keeper. */
void host_instance_made(void);
void host_instance_freed(void);
/* A message of pythonfmu's (or pythonfmu3's) error handler as the host should read it:
 * "Fatal py exception encountered: [doStep] PyObject_CallMethod\nValueError('x')" -> "x"
 * (an exception of another type keeps it: "KeyError: x"); any other message unchanged.
 * Our slaves' ValueErrors name the instance, the block and the variable. */
void host_clean_message(const char *message, char *out, size_t size);
/* 1 if the file holds text (shorter than 256 bytes), 0 if not or it cannot be read. */
int host_file_contains(const char *path, const char *text);
/* 1 if the FMU's entry module (<resources>/<module>.py, written by our build) says that
 * its block serves model exchange ("_heli_model_exchange = True"): a block with
 * continuous states. (Not the modelDescription: a host may unpack only the binaries and
 * resources.) */
int host_model_exchange(const char *resources);
/* The FMU's entry module, named in <resources>/slavemodule.txt; 0 if there is none. */
int host_entry_module(const char *resources, char *out, size_t size);
#endif
