/* What an instance of a native block does, whatever the FMI version: its state, the
 * checks of every value that comes in, the phases and every error message, on the model
 * behind model_interface.h. fmi2Functions.c maps FMI 2.0 onto these functions; an
 * fmi3Functions.c would map FMI 3.0 onto the same ones.
 *
 * The rules and the wording are those of the Python FMUs (fmus/common/slave.py): an input
 * must be finite; a parameter must be finite and is fixed at the end of initialisation;
 * the parameters are validated there (the model's message); doStep needs an initialised
 * instance and a positive step. Each function returns 0 on success, else 1 with the
 * message in `message`, begun with "<instance> (<block>): " as slave.py's _where; a set
 * returns 2 if vr is no settable variable of that kind. */
#ifndef HELI_INSTANCE_H
#define HELI_INSTANCE_H

#include "model.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* The phases of FMI's state machine that the blocks tell apart (FMI 2.0 §4.2.4, FMI 3.0
 * §4.2): a call out of its phase is refused with a message, so that a host's mistake
 * (doStep after terminate, a second exitInitializationMode re-initialising the model
 * mid-run) is reported instead of silently computing something else. */
#if defined(HELI_CLOCKED) || defined(HELI_MODEL_EXCHANGE)
#define HELI_EVENT_MODES 1
#endif
enum { PHASE_INSTANTIATED, PHASE_INITIALIZATION, PHASE_STEPPING, PHASE_TERMINATED
#ifdef HELI_EVENT_MODES
       /* the clocked build (HELI_CLOCKED in the generated variables.h) and a block with
        * model exchange (HELI_MODEL_EXCHANGE): event mode (FMI 3.0's co-simulation with
        * event mode, model exchange), model exchange's continuous-time mode, scheduled
        * execution's clock activation mode; PHASE_STEPPING is step mode */
       , PHASE_EVENT, PHASE_CONTINUOUS, PHASE_CLOCK_ACTIVATION
#endif
};
#define PHASE_BIT(phase) (1u << (phase))

#ifdef HELI_CLOCKED
/* The number of outputs: the length of the held outputs. */
#define HELI_COUNT_ONE(name, vr) + 1
enum { N_REAL_OUTPUTS = 0 REAL_OUTPUTS(HELI_COUNT_ONE) };
#undef HELI_COUNT_ONE
#endif

/* Everything an FMU state holds: plain data, saved and restored by copying it. */
typedef struct {
    Model model;
    int initialized;       /* Python: BlockSlave.initialized (parameters fixed) */
    int phase;             /* PHASE_*; Python: BlockFacade._phase */
    int exchange;          /* instantiated for model exchange */
    double time;           /* end of the last communication step */
#ifdef HELI_CLOCKED
    double start;          /* the start time (the clock's first tick) */
    double interval;       /* the interval of the input clock SAMPLE_NAME */
    int interval_reported; /* fmi3GetIntervalDecimal said fmi3IntervalChanged once */
    int clock_active;      /* SAMPLE_NAME set active in event mode, not yet updated */
    double held[N_REAL_OUTPUTS + 1];   /* the outputs of the last activation, in the
                                          order of REAL_OUTPUTS */
#endif
} BlockState;

typedef struct {
    char buf[600];
    Text text;
} Message;

/* The message "<instance> (<block>): ", for the caller to go on. */
Text *message_begin(Message *message, const char *instance);
/* The whole message "<instance> (<block>): <what>", or with a number after it. */
const char *message_what(Message *message, const char *instance, const char *what);
const char *message_number(Message *message, const char *instance, const char *what,
                           unsigned long number);

/* Parameters at their defaults, the model at its start, not initialised (instantiation
 * and reset). */
void state_reset(BlockState *s);

/* A get returns 1, or 0 if vr is no variable of that kind. */
int state_get_real(BlockState *s, unsigned vr, double *value);
int state_set_real(BlockState *s, const char *instance, unsigned vr, double value,
                   Message *message);
/* Integer and Boolean variables are parameters only (docs/model.md §5); `boolean` picks the kind. */
int state_get_int(BlockState *s, unsigned vr, int boolean, int *value);
int state_set_int(BlockState *s, const char *instance, unsigned vr, int boolean, int value,
                  Message *message);
/* The life-cycle calls, each refused (1, the message naming `call`) out of its phase:
 * setup (FMI 2.0's fmi2SetupExperiment, or FMI 3.0's start time) and enter only after
 * instantiation or reset, exit only in initialisation mode, terminate only in step mode. */
int state_setup(BlockState *s, const char *instance, const char *call, double start,
                Message *message);
int state_enter_initialization(BlockState *s, const char *instance, const char *call,
                               Message *message);
int state_exit_initialization(BlockState *s, const char *instance, Message *message);
int state_terminate(BlockState *s, const char *instance, const char *call, Message *message);
int state_do_step(BlockState *s, const char *instance, double t, double h, Message *message);

#ifdef HELI_EVENT_MODES
/* 1 if the phase is one of `phases` (PHASE_BIT()s), else 0 with the message
 * "<call> is not allowed <phase>" (and `why` after it, if not NULL). */
int state_allowed(const BlockState *s, const char *instance, const char *call,
                  unsigned phases, const char *why, Message *message);
#endif

#ifdef HELI_MODEL_EXCHANGE
/* Model exchange's calls (FMI 2.0 and 3.0 alike), each refused out of its phase: event
 * mode from continuous-time mode (or event mode), continuous-time mode from event mode,
 * the time (event and continuous-time mode, finite), the states (finite); the event
 * iteration's update in event mode (*changed: the states were reset). */
int state_enter_event_mode(BlockState *s, const char *instance, const char *call,
                           Message *message);
int state_enter_continuous(BlockState *s, const char *instance, const char *call,
                           Message *message);
int state_set_time(BlockState *s, const char *instance, const char *call, double time,
                   Message *message);
int state_set_states(BlockState *s, const char *instance, const char *call,
                     const double *x, size_t n, Message *message);
int state_event_update(BlockState *s, const char *instance, const char *call, int *changed,
                       Message *message);
/* A vector of n values (states, derivatives, nominals: N_CONTINUOUS_STATES; event
 * indicators: N_EVENT_INDICATORS) asked for with the right n, after instantiation. */
int state_vector_ready(const BlockState *s, const char *instance, const char *call,
                       size_t n, size_t expected, Message *message);
/* A plumbing file's getter of such a vector (fmi2GetDerivatives,
 * fmi3GetContinuousStateDerivatives, ...), filled by the model's `fill`; expanded where
 * `Instance` (its BlockState `s` and `name`) and report() are the file's own. */
#define HELI_GET_VECTOR(Status, OK, call, expected, fill) \
    Status call(void *comp, double v[], size_t n) \
    { \
        Instance *c = comp; \
        Message message; \
        if (!state_vector_ready(&c->s, c->name, #call, n, expected, &message)) \
            return report(c, message.buf); \
        fill(&c->s.model, v); \
        return OK; \
    }
#endif

#ifdef HELI_CLOCKED
/* The clocked build: the outputs are held from one activation of the clock to the next;
 * an activation at t holds the outputs the unclocked FMU gives at communication point t
 * (the output function on the state before the advance, with the inputs as set), then
 * advances the model as the unclocked doStep(t, interval) does. */

/* The outputs as they are now, held (exitInitializationMode). */
void state_hold_outputs(BlockState *s);
/* The activation of the clock at t: hold the outputs, model_step(t, interval), time t. */
void state_activate(BlockState *s, double t);
/* The tick of the clock nearest to the instance's time: start + k interval (as a master
 * computes its communication points), k = round((time - start) / interval). */
double state_tick_time(const BlockState *s);
/* The clock's interval, in initialisation mode only, finite and > 0. */
int state_set_interval(BlockState *s, const char *instance, double interval,
                       Message *message);
#endif

/* A resource location the FMU accepts (it reads no resources, so none is opened): a local
 * file URI (file:/p, file:///p, file://localhost/p), an absolute path, or none at all.
 * A remote host or another scheme (http:) is refused, as the Python FMUs refuse it. */
int location_is_local(const char *uri);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
