/* The proxy: an FMU binary for this machine (Linux) that runs the FMU's real binary in a
 * process of its own (server.c) and forwards every FMI call to it (protocol.h). Built
 * once for FMI 2.0 (-DPROXY_FMI=2) and once for FMI 3.0 (-DPROXY_FMI=3), it exports the
 * whole API of its standard, so that any importer (fmpy, the master's compiled loop, a C
 * host) loads it as the FMU's own binary.
 *
 * Beside it, <its name>.remote says how the server is started (three lines):
 *     runner wine|native
 *     server PATH          (relative to the proxy's folder)
 *     library PATH         (the FMU's real binary, likewise)
 * wine: HELI_COSIM_WINE, else /usr/lib/wine/wine64, wine64 or wine on the PATH.
 *
 * One round trip per communication step where it can: in step mode a set is sent with
 * the next call that needs an answer (doStep, mostly), and doStep's reply brings the
 * values of the getter called after the previous step, which the next such get takes
 * without asking. A server that dies or does not answer within HELI_COSIM_CALL_TIMEOUT
 * seconds (default 600) fails the call with fmi2Error/fmi3Error and a message naming the
 * call and how it ended; the instance can then only be freed. */
#define _GNU_SOURCE
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>
#include "protocol.h"
#include "process.h"           /* (fmus/common/forward) */

#if PROXY_FMI == 3
#include "fmi3Functions.h"
#define OK_ fmi3OK
#define ERROR_ fmi3Error
typedef fmi3Status Status;
#else
#include "fmi2Functions.h"
#define OK_ fmi2OK
#define ERROR_ fmi2Error
typedef fmi2Status Status;
#endif

extern char **environ;

typedef struct {
    pid_t pid;
    int to, from;                   /* the server's stdin, stdout */
    Wire req, rep, pending;
    uint32_t npending;
    char *name;
    int dead, stepping, closed;
    char death[400];
    double timeout;                 /* seconds */
    ChannelHead *channel;           /* the shared channel (protocol.h), or NULL: pipes */
    char channel_path[64];
    Wire batch;                     /* the replies of the last batch (channel) */
    int budget;                     /* polls before sleeping (protocol.h adapt()) */
#if PROXY_FMI == 3
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
#else
    const fmi2CallbackFunctions *cb;
#endif
    /* prefetch: the getter learned after a step, and the values doStep brought */
    int learn, have_spec, cached;
    uint32_t pf_type, pf_nvr;
    unsigned *pf_vr;
    size_t pf_n;
    Wire pf_values;
    char **kept;                    /* the strings and binaries the last get returned: */
    size_t kept_n;                  /* valid until the instance's next call (FMI) */
} Proxy;

/* Keep n new values (copies of a reply's strings or binaries) for the caller. */
static char **keep(Proxy *p, size_t n)
{
    for (size_t i = 0; i < p->kept_n; i++) free(p->kept[i]);
    free(p->kept);
    p->kept = calloc(n ? n : 1, sizeof *p->kept);
    p->kept_n = p->kept ? n : 0;
    return p->kept;
}

/* -- messages to the host -------------------------------------------------------------- */

static void host_log(Proxy *p, int status, const char *category, const char *message)
{
#if PROXY_FMI == 3
    if (p->log) p->log(p->env, (fmi3Status)status, category ? category : "", message);
#else
    if (p->cb && p->cb->logger)
        p->cb->logger(p->cb->componentEnvironment, p->name, (fmi2Status)status,
                      category ? category : "", "%s", message);
#endif
}

static Status failed(Proxy *p, const char *fmt, const char *what)
{
    char text[600];
    snprintf(text, sizeof text, fmt, what);
    host_log(p, ERROR_, "logStatusError", text);
    return ERROR_;
}

/* -- the server's process ----------------------------------------------------------------- */

static const char *signal_name(int sig)
{
    switch (sig) {
    case SIGSEGV: return "SIGSEGV"; case SIGABRT: return "SIGABRT"; case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE"; case SIGILL: return "SIGILL"; case SIGKILL: return "SIGKILL";
    case SIGTERM: return "SIGTERM"; default: return "a signal";
    }
}

/* The server is gone: say how, in p->death, once. */
static void died(Proxy *p, const char *call, int timed_out)
{
    if (p->dead) return;
    p->dead = 1;
    int status = 0;
    if (timed_out) {
        kill(p->pid, SIGKILL);
        waitpid(p->pid, &status, 0);
        snprintf(p->death, sizeof p->death, "its process did not answer %s within %g s "
                 "(the call timeout) and was ended", call, p->timeout);
    } else if (waitpid(p->pid, &status, 0) == p->pid && WIFSIGNALED(status)) {
        snprintf(p->death, sizeof p->death, "its process was ended by signal %d (%s) in %s",
                 WTERMSIG(status), signal_name(WTERMSIG(status)), call);
    } else if (WIFEXITED(status)) {
        snprintf(p->death, sizeof p->death, "its process exited with status %d in %s",
                 WEXITSTATUS(status), call);
    } else {
        snprintf(p->death, sizeof p->death, "its process ended in %s", call);
    }
    p->pid = 0;
}

/* 1 read, 0 the pipe closed, -1 timed out (../../../fmus/common/forward/process.c) */
static int read_all(Proxy *p, void *data, size_t n)
{
    return forward_read_all(p->from, data, n, p->timeout);
}

#define write_all forward_write_all

/* Read one reply into p->rep, its logs passed to the host; returns its status, or -1. */
static int reply(Proxy *p, const char *call)
{
    uint32_t n = 0;
    int got;
    if (p->channel) {                         /* the next frame of the batch */
        n = get_u32(&p->batch);
        const void *frame = take(&p->batch, n);
        p->rep.size = p->rep.at = 0;
        p->rep.failed = 0;
        put(&p->rep, frame, frame ? n : 0);
        got = frame && !p->rep.failed ? 1 : 0;
        if (!got) { died(p, call, 0); return -1; }
        p->rep.size = n;
    } else {
        got = read_all(p, &n, 4);
        if (got == 1) {
            p->rep.size = p->rep.at = 0;
            p->rep.failed = 0;
            wire_reserve(&p->rep, n);
            got = p->rep.failed ? 0 : read_all(p, p->rep.data, n);
            p->rep.size = n;
        }
    }
    if (got != 1) {
        died(p, call, got < 0);
        return -1;
    }
    int status = get_i32(&p->rep);
    uint32_t logs = get_u32(&p->rep);
    for (uint32_t i = 0; i < logs; i++) {
        char *category, *message;
        int level = get_i32(&p->rep);
        get_str(&p->rep, &category);
        get_str(&p->rep, &message);
        host_log(p, level, category, message ? message : "");
        free(category);
        free(message);
    }
    return p->rep.failed ? -1 : status;
}

/* The pending frames and the request through the channel, the replies back into
 * p->batch; 0 if the server is gone (died() says how). */
static int exchange(Proxy *p, const char *name)
{
    ChannelHead *h = p->channel;
    unsigned char *area = CHANNEL_REQUEST(h);
    memcpy(area, p->pending.data, p->pending.size);
    memcpy(area + p->pending.size, p->req.data, p->req.size);
    h->request_size = (uint32_t)(p->pending.size + p->req.size);
    uint32_t seen = h->reply_seq;
    store_seq(&h->request_seq, h->request_seq + 1);
    if (load_seq(&h->server_sleeps)) {
        char wake = 1;
        if (!write_all(p->to, &wake, 1)) return 0;
    }
    int polls = 0, slept = 0;
    while (load_acquire(&h->reply_seq) == seen) {
        if (keep_polling(&polls, p->budget)) continue;
        slept = 1;
        store_seq(&h->proxy_sleeps, 1);
        if (load_seq(&h->reply_seq) == seen) {
            char wake;
            int got = read_all(p, &wake, 1);
            if (got != 1) {
                store_seq(&h->proxy_sleeps, 0);
                died(p, name, got < 0);
                return 0;
            }
        }
        store_seq(&h->proxy_sleeps, 0);
        polls = 0;
    }
    adapt(&p->budget, slept);
    size_t size = h->reply_size;
    if (size > CHANNEL_AREA) return 0;
    p->batch.size = p->batch.at = 0;
    p->batch.failed = 0;
    put(&p->batch, CHANNEL_REPLY(h), size);
    return !p->batch.failed;
}

static void begin(Proxy *p, uint32_t op)
{
    frame_begin(&p->req);
    put_u32(&p->req, op);
}

/* Send the pending sets and the request; the worst status of their replies (the
 * request's results left in p->rep), or fmi2Error/fmi3Error if the server is gone. */
static Status call(Proxy *p, const char *name)
{
    frame_end(&p->req, 0);
    if (p->dead) return failed(p, "%s", p->death);
    if (p->req.failed || p->pending.failed) return failed(p, "%s: out of memory", name);
    uint32_t earlier = p->npending;
    int ok;
    if (p->channel) {
        if (p->pending.size + p->req.size > CHANNEL_AREA) {
            p->pending.size = 0;
            p->npending = 0;
            return failed(p, "%s: a message larger than the 8 MB the channel to the FMU's "
                          "process carries", name);
        }
        ok = exchange(p, name);
    } else {
        ok = (!p->npending || write_all(p->to, p->pending.data, p->pending.size))
             && write_all(p->to, p->req.data, p->req.size);
    }
    p->pending.size = 0;
    p->npending = 0;
    if (!ok) {
        died(p, name, 0);
        return failed(p, "%s", p->death);
    }
    int worst = 0;
    for (uint32_t i = 0; i <= earlier; i++) {
        int status = reply(p, name);
        if (status < 0) return failed(p, "%s", p->death);
        if (status > worst) worst = status;
    }
    return (Status)worst;
}

/* A set in step mode goes with the next call that needs an answer. */
static Status defer(Proxy *p)
{
    frame_end(&p->req, 0);
    if (p->dead) return failed(p, "%s", p->death);
    put(&p->pending, p->req.data, p->req.size);
    p->npending++;
    p->cached = 0;
    if (p->pending.size > 16384) {            /* (replies must not fill their pipe) */
        begin(p, OP_NOTHING);                 /* flushed with a call that does nothing */
        return call(p, "a set");
    }
    return OK_;
}

/* The server's command line: argv for `runner` (wine: wine's program, then ours). */
static int spawn_server(Proxy *p, int wine, char *server, const char *version, char *lib,
                        char **env)
{
    int spawned = -1;
    Child child = {0};
    if (wine) {
        const char *choices[] = {getenv("HELI_COSIM_WINE"), "/usr/lib/wine/wine64", "wine64",
                                 "wine"};
        for (int i = 0; i < 4 && spawned != 0; i++) {
            if (!choices[i] || !*choices[i]) continue;
            char *argv[] = {(char *)choices[i], server, (char *)version, lib, NULL};
            spawned = forward_spawn(&child, argv, env, 1);
        }
    } else {
        char *argv[] = {server, (char *)version, lib, NULL};
        spawned = forward_spawn(&child, argv, env, 0);
    }
    p->pid = child.pid;
    p->to = child.to;
    p->from = child.from;
    return spawned;
}

static int start_server(Proxy *p, const char *version)
{
    char config[4096], dir[4096], line[4096], runner[64] = "", server[4096] = "", lib[4096] = "";
    if (!forward_sibling((void *)start_server, ".remote", config, sizeof config)) return 0;
    snprintf(dir, sizeof dir, "%s", config);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0;
    FILE *f = fopen(config, "r");
    if (!f) { snprintf(p->death, sizeof p->death, "no %s beside the proxy", config); return 0; }
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = 0;
        if (!strncmp(line, "runner ", 7)) snprintf(runner, sizeof runner, "%s", line + 7);
        else if (!strncmp(line, "server ", 7)) snprintf(server, sizeof server, "%s/%s", dir, line + 7);
        else if (!strncmp(line, "library ", 8)) snprintf(lib, sizeof lib, "%s/%s", dir, line + 8);
    }
    fclose(f);
    chmod(server, 0755);                   /* (an FMU's zip keeps no file modes) */
    int wine = !strcmp(runner, "wine");
    /* the shared channel: a file in /dev/shm both map, removed once the server has it */
    char channel_env[128] = "";
    snprintf(p->channel_path, sizeof p->channel_path, "/dev/shm/heli-fmu-XXXXXX");
    p->channel = forward_create_shared(p->channel_path, CHANNEL_BYTES);
    if (p->channel) {
        snprintf(channel_env, sizeof channel_env, "HELI_COSIM_SERVER_CHANNEL=%s%s",
                 wine ? "Z:" : "", p->channel_path);
        if (wine)
            for (char *c = channel_env + 26; *c; c++) if (*c == '/') *c = '\\';
    } else {
        p->channel_path[0] = 0;
    }
    /* the environment, with wine kept quiet and without its Mono/Gecko prompts */
    size_t n = 0;
    while (environ[n]) n++;
    char **env = calloc(n + 4, sizeof *env);
    size_t k = 0;
    for (size_t i = 0; i < n; i++)
        if (strncmp(environ[i], "HELI_COSIM_SERVER_CHANNEL=", 26)) env[k++] = environ[i];
    if (channel_env[0]) env[k++] = channel_env;
    if (wine && !getenv("WINEDEBUG")) env[k++] = "WINEDEBUG=-all";
    if (wine && !getenv("WINEDLLOVERRIDES")) env[k++] = "WINEDLLOVERRIDES=mscoree,mshtml=";
    int spawned = spawn_server(p, wine, server, version, lib, env);
    free(env);
    if (spawned != 0) {
        snprintf(p->death, sizeof p->death, "cannot start its server %s%s: %s",
                 wine ? "under wine: " : "", server, strerror(spawned));
        return 0;
    }
    signal(SIGPIPE, SIG_IGN);              /* a dead server: an error, not the host's end */
    char hello = 0;                        /* C: it mapped the channel; P: pipes */
    int got = read_all(p, &hello, 1);
    if (p->channel_path[0]) { unlink(p->channel_path); p->channel_path[0] = 0; }
    if (got != 1) {
        died(p, "its start", got < 0);
        return 0;
    }
    if (hello != 'C' && p->channel) {
        munmap(p->channel, CHANNEL_BYTES);
        p->channel = NULL;
    }
    return 1;
}

static Proxy *proxy_new(const char *name, const char *version)
{
    Proxy *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->name = strdup(name ? name : "");
    p->budget = CHANNEL_SPIN;
    const char *timeout = getenv("HELI_COSIM_CALL_TIMEOUT");
    p->timeout = timeout && *timeout ? atof(timeout) : 600.0;
    if (!start_server(p, version)) {
        p->dead = 1;
        if (!p->death[0]) snprintf(p->death, sizeof p->death, "cannot start its server");
    }
    return p;
}

static void proxy_free(Proxy *p)
{
    if (!p) return;
    if (!p->dead && p->pid) {
        p->pending.size = 0;
        p->npending = 0;
        begin(p, OP_FREE);
        call(p, "FreeInstance");
    }
    if (p->to) close(p->to);
    if (p->from) close(p->from);
    if (p->pid) forward_end(p->pid, 2.0);        /* 2 s to exit, then ended */
    if (p->channel) munmap(p->channel, CHANNEL_BYTES);
    if (p->channel_path[0]) unlink(p->channel_path);
    free(p->batch.data);
    free(p->req.data); free(p->rep.data); free(p->pending.data); free(p->pf_values.data);
    keep(p, 0);
    free(p->kept);
    free(p->pf_vr); free(p->name);
    free(p);
}

/* -- values ------------------------------------------------------------------------------- */

/* The request OP_GET and OP_SET begin with: the type, the value references, nValues. */
static void values_head(Proxy *p, uint32_t op, uint32_t type, const unsigned vr[], size_t nvr,
                        size_t n)
{
    begin(p, op);
    put_u32(&p->req, type);
    put_u32(&p->req, (uint32_t)nvr);
    put(&p->req, vr, nvr * sizeof *vr);
    put_u64(&p->req, n);
}

static Status get_values(Proxy *p, const char *name, uint32_t type, const unsigned vr[],
                         size_t nvr, void *values, size_t n)
{
    size_t bytes = n * TYPE_SIZE[type];
    if (p->cached && p->pf_type == type && p->pf_nvr == nvr && p->pf_n == n &&
        !memcmp(p->pf_vr, vr, nvr * sizeof *vr) && p->pf_values.size == bytes) {
        memcpy(values, p->pf_values.data, bytes);        /* brought by doStep */
        return OK_;
    }
    if (p->learn && TYPE_SIZE[type] && p->stepping) {    /* the getter after a step */
        unsigned *copy = malloc((nvr ? nvr : 1) * sizeof *copy);
        if (copy) {
            memcpy(copy, vr, nvr * sizeof *vr);
            free(p->pf_vr);
            p->pf_vr = copy;
            p->pf_type = type;
            p->pf_nvr = (uint32_t)nvr;
            p->pf_n = n;
            p->have_spec = 1;
        }
        p->learn = 0;
    }
    p->cached = 0;
    values_head(p, OP_GET, type, vr, nvr, n);
    Status status = call(p, name);
    if (status > 1) return status;
    if (type == T_STRING) {
        /* the strings stay valid until the next call: kept in the reply's copy */
        const char **out = values;
        char **kept = keep(p, n);
        for (size_t i = 0; i < n && kept; i++) out[i] = get_str(&p->rep, &kept[i]);
    } else {
        get_into(&p->rep, values, bytes);
    }
    return p->rep.failed ? failed(p, "%s: a broken reply", name) : status;
}

static Status set_values(Proxy *p, const char *name, uint32_t type, const unsigned vr[],
                         size_t nvr, const void *values, size_t n)
{
    values_head(p, OP_SET, type, vr, nvr, n);
    if (type == T_STRING) {
        const char *const *s = values;
        for (size_t i = 0; i < n; i++) put_str(&p->req, s[i]);
    } else {
        put(&p->req, values, n * TYPE_SIZE[type]);
    }
    p->cached = 0;
    if (p->stepping) return defer(p);
    return call(p, name);
}

/* doStep, with the learned getter's values brought back; FMI 3.0's results in out. */
static Status do_step(Proxy *p, const char *name, double t, double h, int no_set_prior,
                      uint32_t out[3], double *last)
{
    begin(p, OP_DO_STEP);
    put_f64(&p->req, t);
    put_f64(&p->req, h);
    put_u32(&p->req, (uint32_t)no_set_prior);
    put_u32(&p->req, (uint32_t)p->have_spec);
    if (p->have_spec) {
        put_u32(&p->req, p->pf_type);
        put_u32(&p->req, p->pf_nvr);
        put(&p->req, p->pf_vr, p->pf_nvr * sizeof *p->pf_vr);
        put_u64(&p->req, p->pf_n);
    }
    p->cached = 0;
    Status status = call(p, name);
    if (status > 1) return status;
#if PROXY_FMI == 3
    for (int i = 0; i < 3; i++) out[i] = get_u32(&p->rep);
    *last = get_f64(&p->rep);
#else
    (void)out; (void)last;
#endif
    if (p->have_spec) {
        size_t bytes = p->pf_n * TYPE_SIZE[p->pf_type];
        const void *values = take(&p->rep, bytes);
        int got = get_i32(&p->rep);
        if (values && got <= 1) {
            p->pf_values.size = 0;
            put(&p->pf_values, values, bytes);
            p->cached = !p->pf_values.failed;
        }
    }
    p->learn = !p->have_spec;
    return p->rep.failed ? failed(p, "%s: a broken reply", name) : status;
}

/* A call of no arguments and no results. */
static Status plain(Proxy *p, uint32_t op, const char *name)
{
    if (!p) return ERROR_;
    p->cached = 0;
    begin(p, op);
    return call(p, name);
}

static Status doubles_out(Proxy *p, uint32_t op, const char *name, double x[], size_t n)
{
    p->cached = 0;
    begin(p, op);
    put_u64(&p->req, n);
    Status status = call(p, name);
    if (status <= 1) get_into(&p->rep, x, n * sizeof *x);
    return status;
}

static Status set_states(Proxy *p, const char *name, const double x[], size_t n)
{
    p->cached = 0;
    begin(p, OP_SET_CONTINUOUS_STATES);
    put_u64(&p->req, n);
    put(&p->req, x, n * sizeof *x);
    return call(p, name);
}

static Status state_op(Proxy *p, uint32_t op, const char *name, uint64_t in, uint64_t *out)
{
    p->cached = 0;
    begin(p, op);
    if (op != OP_GET_STATE) put_u64(&p->req, in);
    Status status = call(p, name);
    if (out && status <= 1) *out = get_u64(&p->rep);
    return status;
}

static Status serialized_size(Proxy *p, const char *name, void *state, size_t *size)
{
    uint64_t n = 0;
    Status s = state_op(p, OP_SERIALIZED_SIZE, name, (uint64_t)(uintptr_t)state, &n);
    *size = (size_t)n;
    return s;
}

static Status serialize(Proxy *p, const char *name, void *state, void *bytes, size_t size)
{
    p->cached = 0;
    begin(p, OP_SERIALIZE);
    put_u64(&p->req, (uint64_t)(uintptr_t)state);
    put_u64(&p->req, size);
    Status status = call(p, name);
    if (status <= 1) get_into(&p->rep, bytes, size);
    return status;
}

static Status deserialize(Proxy *p, const char *name, const void *bytes, size_t size,
                          void **state)
{
    p->cached = 0;
    begin(p, OP_DESERIALIZE);
    put_u64(&p->req, size);
    put(&p->req, bytes, size);
    Status status = call(p, name);
    if (status <= 1) *state = (void *)(uintptr_t)get_u64(&p->rep);
    return status;
}

static Status directional(Proxy *p, const char *name, const unsigned u[], size_t nu,
                          const unsigned k[], size_t nk, const double seed[], size_t nseed,
                          double sens[], size_t nsens)
{
    p->cached = 0;
    begin(p, OP_DIRECTIONAL_DERIVATIVE);
    put_u32(&p->req, (uint32_t)nu);
    put(&p->req, u, nu * 4);
    put_u32(&p->req, (uint32_t)nk);
    put(&p->req, k, nk * 4);
    put_u64(&p->req, nseed);
    put(&p->req, seed, nseed * 8);
    put_u64(&p->req, nsens);
    Status status = call(p, name);
    if (status <= 1) get_into(&p->rep, sens, nsens * 8);
    return status;
}

static Status update_discrete(Proxy *p, const char *name, uint32_t out[5], double *next)
{
    p->cached = 0;
    begin(p, OP_UPDATE_DISCRETE_STATES);
    Status status = call(p, name);
    if (status <= 1) {
        for (int i = 0; i < 5; i++) out[i] = get_u32(&p->rep);
        *next = get_f64(&p->rep);
    }
    return status;
}

static Status completed_step(Proxy *p, const char *name, int no_set_prior, uint32_t out[2])
{
    p->cached = 0;
    begin(p, OP_COMPLETED_INTEGRATOR_STEP);
    put_u32(&p->req, (uint32_t)no_set_prior);
    Status status = call(p, name);
    if (status <= 1) { out[0] = get_u32(&p->rep); out[1] = get_u32(&p->rep); }
    return status;
}

static Status set_time(Proxy *p, const char *name, double t)
{
    p->cached = 0;
    begin(p, OP_SET_TIME);
    put_f64(&p->req, t);
    return call(p, name);
}

static Status debug_logging(Proxy *p, const char *name, int on, size_t n,
                            const char *const categories[])
{
    begin(p, OP_SET_DEBUG_LOGGING);
    put_u32(&p->req, (uint32_t)on);
    put_u32(&p->req, (uint32_t)n);
    for (size_t i = 0; i < n; i++) put_str(&p->req, categories[i]);
    return call(p, name);
}

static Status experiment(Proxy *p, uint32_t op, const char *name, int tol_defined, double tol,
                         double start, int stop_defined, double stop)
{
    begin(p, op);
    put_u32(&p->req, (uint32_t)tol_defined);
    put_f64(&p->req, tol);
    put_f64(&p->req, start);
    put_u32(&p->req, (uint32_t)stop_defined);
    put_f64(&p->req, stop);
    return call(p, name);
}

static Status instantiate(Proxy *p, const char *name, uint32_t kind, const char *token,
                          const char *location, int visible, int logging, int event_mode,
                          int early_return)
{
    begin(p, OP_INSTANTIATE);
    put_u32(&p->req, kind);
    put_str(&p->req, name);
    put_str(&p->req, token);
    put_str(&p->req, location);
    put_u32(&p->req, (uint32_t)visible);
    put_u32(&p->req, (uint32_t)logging);
    put_u32(&p->req, (uint32_t)event_mode);
    put_u32(&p->req, (uint32_t)early_return);
    return call(p, "Instantiate");
}

#if PROXY_FMI == 3
#include "proxy3.h"
#else
#include "proxy2.h"
#endif
