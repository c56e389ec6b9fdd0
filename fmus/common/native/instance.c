/* What an instance of a native block does, whatever the FMI version (instance.h). */
#include <math.h>
#include "instance.h"
#include "uri.h"

Text *message_begin(Message *message, const char *instance)
{
    text_start(&message->text, message->buf, sizeof message->buf);
    text_add(&message->text, instance);
    text_add(&message->text, " (" BLOCK_NAME "): ");
    return &message->text;
}

const char *message_what(Message *message, const char *instance, const char *what)
{
    text_add(message_begin(message, instance), what);
    return message->buf;
}

const char *message_number(Message *message, const char *instance, const char *what,
                           unsigned long number)
{
    Text *t = message_begin(message, instance);
    text_add(t, what);
    text_unsigned(t, number);
    return message->buf;
}

void state_reset(BlockState *s)
{
    Model *m = &s->model;
#define HELI_DEFAULT(name, vr, start) m->p.name = start;
    REAL_PARAMETERS(HELI_DEFAULT)
    INTEGER_PARAMETERS(HELI_DEFAULT)
    BOOLEAN_PARAMETERS(HELI_DEFAULT)
#undef HELI_DEFAULT
    model_construct(m);             /* Python: the model's __init__ */
    s->initialized = 0;
    s->phase = PHASE_INSTANTIATED;
    s->time = 0.0;
#ifdef HELI_CLOCKED
    s->start = 0.0;
    s->interval = SAMPLE_INTERVAL;
    s->interval_reported = 0;
    s->clock_active = 0;
    for (int i = 0; i <= N_REAL_OUTPUTS; i++) s->held[i] = 0.0;
#endif
}

/* -- lookups through the generated lists ------------------------------------------------ */

static const char *parameter_name(unsigned vr)
{
    switch (vr) {
#define HELI_CASE(name, ref, start) case ref: return #name;
    REAL_PARAMETERS(HELI_CASE)
    INTEGER_PARAMETERS(HELI_CASE)
    BOOLEAN_PARAMETERS(HELI_CASE)
#undef HELI_CASE
    default: return "?";
    }
}

/* The parameter with value reference vr (NULL if there is none). */
#define HELI_FIELD_CASE(name, ref, start) case ref: return &m->p.name;
#define HELI_PARAMETER_LOOKUP(function, type, LIST) \
    static type *function(Model *m, unsigned vr) \
    { \
        (void)m;                   /* unused in a block without such parameters */ \
        switch (vr) { LIST(HELI_FIELD_CASE) default: return NULL; } \
    }
HELI_PARAMETER_LOOKUP(real_parameter, double, REAL_PARAMETERS)
HELI_PARAMETER_LOOKUP(integer_parameter, int, INTEGER_PARAMETERS)
HELI_PARAMETER_LOOKUP(boolean_parameter, int, BOOLEAN_PARAMETERS)

static double *real_input(Model *m, unsigned vr, const char **name)
{
    (void)m; (void)name;       /* unused in a block without inputs */
    switch (vr) {
#define HELI_CASE(input, ref, start) case ref: *name = #input; return &m->input;
    REAL_INPUTS(HELI_CASE)
#undef HELI_CASE
    default: return NULL;
    }
}

/* -- messages ------------------------------------------------------------------------------ */

/* "parameter 'k_t1' is fixed", as slave.py's parameter setter says it. */
static int parameter_fixed(const char *instance, unsigned vr, Message *message)
{
    Text *t = message_begin(message, instance);
    text_add(t, "parameter '");
    text_add(t, parameter_name(vr));
    text_add(t, "' is fixed; set it before the end of initialisation");
    return 1;
}

static int not_finite(const char *instance, const char *kind, const char *name, double value,
                      Message *message)
{
    Text *t = message_begin(message, instance);
    text_add(t, kind);
    text_add(t, " '");
    text_add(t, name);
    text_add(t, "' = ");
    text_real(t, value);
    text_add(t, " is not finite");
    return 1;
}

/* -- values ---------------------------------------------------------------------------------- */

#ifdef HELI_CLOCKED
static const unsigned OUTPUT_VRS[N_REAL_OUTPUTS + 1] = {
#define HELI_VR_ITEM(name, vr) vr,
    REAL_OUTPUTS(HELI_VR_ITEM)
#undef HELI_VR_ITEM
    0u};

/* The index of output vr in `held`, -1 if vr is no output. */
static int held_index(unsigned vr)
{
    for (int i = 0; i < N_REAL_OUTPUTS; i++)
        if (OUTPUT_VRS[i] == vr) return i;
    return -1;
}

/* Outputs are the held ones after initialisation, except in event mode with the clock
 * active and not yet updated: then the output function, before the advance. */
static int outputs_held(const BlockState *s)
{
    return s->phase >= PHASE_STEPPING && !(s->phase == PHASE_EVENT && s->clock_active);
}
#endif

int state_get_real(BlockState *s, unsigned vr, double *value)
{
    Model *m = &s->model;
    const char *name;
    double *var;
#ifdef HELI_CLOCKED
    int i = held_index(vr);
    if (i >= 0 && outputs_held(s)) {
        *value = s->held[i];
        return 1;
    }
#endif
    if (model_output(m, vr, value)) return 1;
    if (!(var = real_input(m, vr, &name)) && !(var = real_parameter(m, vr))) return 0;
    *value = *var;
    return 1;
}

static const char *const PHASE_NAMES[] = {
    "after instantiation (before initialisation mode)", "in initialisation mode",
    "in step mode", "after terminate (reset the instance first)",
    "in event mode", "in continuous-time mode", "in clock activation mode"};

/* "<call> is not allowed <phase>". */
static int wrong_phase(const BlockState *s, const char *instance, const char *call,
                       Message *message)
{
    Text *t = message_begin(message, instance);
    text_add(t, call);
    text_add(t, " is not allowed ");
    text_add(t, PHASE_NAMES[s->phase]);
    return 1;
}

/* A set after terminate: FMI allows none (nothing would use the value). */
static int set_after_terminate(const BlockState *s, const char *instance, Message *message)
{
    return wrong_phase(s, instance, "setting a variable", message);
}

int state_set_real(BlockState *s, const char *instance, unsigned vr, double value,
                   Message *message)
{
    Model *m = &s->model;
    const char *name;
    double *var;
    if ((var = real_input(m, vr, &name))) {
        if (s->phase == PHASE_TERMINATED) return set_after_terminate(s, instance, message);
#ifdef HELI_CLOCKED
        if (s->phase == PHASE_STEPPING || s->phase == PHASE_CONTINUOUS) {
            Text *t = message_begin(message, instance);
            text_add(t, "setting the clocked input '");
            text_add(t, name);
            text_add(t, "' is not allowed ");
            text_add(t, PHASE_NAMES[s->phase]);
            text_add(t, " (clocked variables change only when their clock '" SAMPLE_NAME
                        "' is active: set it in event mode)");
            return 1;
        }
#endif
        if (!isfinite(value)) return not_finite(instance, "input", name, value, message);
        *var = value;
        model_input_changed(m);
        return 0;
    }
    if (!(var = real_parameter(m, vr))) return 2;
    if (s->phase == PHASE_TERMINATED) return set_after_terminate(s, instance, message);
    if (s->initialized) return parameter_fixed(instance, vr, message);
    if (!isfinite(value))
        return not_finite(instance, "parameter", parameter_name(vr), value, message);
    *var = value;
    model_initialize(m);   /* outputs reflect the parameters in initialisation */
    return 0;
}

static int *int_parameter(Model *m, unsigned vr, int boolean)
{
    return boolean ? boolean_parameter(m, vr) : integer_parameter(m, vr);
}

int state_get_int(BlockState *s, unsigned vr, int boolean, int *value)
{
    int *par = int_parameter(&s->model, vr, boolean);
    if (!par) return 0;
    *value = *par;
    return 1;
}

int state_set_int(BlockState *s, const char *instance, unsigned vr, int boolean, int value,
                  Message *message)
{
    int *par = int_parameter(&s->model, vr, boolean);
    if (!par) return 2;
    if (s->phase == PHASE_TERMINATED) return set_after_terminate(s, instance, message);
    if (s->initialized) return parameter_fixed(instance, vr, message);
    *par = boolean ? value != 0 : value;
    model_initialize(&s->model);
    return 0;
}

/* -- phases ------------------------------------------------------------------------------------ */

int state_setup(BlockState *s, const char *instance, const char *call, double start,
                Message *message)
{
    if (s->phase != PHASE_INSTANTIATED) return wrong_phase(s, instance, call, message);
    s->time = start;
#ifdef HELI_CLOCKED
    s->start = start;
#endif
    return 0;
}

int state_enter_initialization(BlockState *s, const char *instance, const char *call,
                               Message *message)
{
    if (s->phase != PHASE_INSTANTIATED) return wrong_phase(s, instance, call, message);
    s->phase = PHASE_INITIALIZATION;
    return 0;
}

int state_terminate(BlockState *s, const char *instance, const char *call, Message *message)
{
#ifdef HELI_EVENT_MODES
    if (!state_allowed(s, instance, call, PHASE_BIT(PHASE_STEPPING) | PHASE_BIT(PHASE_EVENT) |
                       PHASE_BIT(PHASE_CONTINUOUS) | PHASE_BIT(PHASE_CLOCK_ACTIVATION),
                       NULL, message))
        return 1;
#else
    if (s->phase != PHASE_STEPPING) return wrong_phase(s, instance, call, message);
#endif
    s->phase = PHASE_TERMINATED;
    return 0;
}

int state_exit_initialization(BlockState *s, const char *instance, Message *message)
{
    if (s->phase != PHASE_INITIALIZATION)
        return wrong_phase(s, instance, "exitInitializationMode", message);
    if (model_validate(&s->model, message_begin(message, instance))) return 1;
    model_initialize(&s->model);
    s->initialized = 1;
    s->phase = PHASE_STEPPING;     /* (the clocked build's caller picks its mode) */
#ifdef HELI_MODEL_EXCHANGE
    if (s->exchange) s->phase = PHASE_EVENT;     /* model exchange goes on in event mode */
#endif
#ifdef HELI_CLOCKED
    state_hold_outputs(s);
#endif
    return 0;
}

int state_do_step(BlockState *s, const char *instance, double t, double h, Message *message)
{
    if (s->phase < PHASE_STEPPING) {
        text_add(message_begin(message, instance),
                 "doStep called before the end of initialisation");
        return 1;
    }
    if (s->phase == PHASE_TERMINATED) return wrong_phase(s, instance, "doStep", message);
#ifdef HELI_EVENT_MODES
    if (s->exchange) {
        text_add(message_begin(message, instance), "doStep is for co-simulation instances; "
                 "this is a model-exchange instance (the importer integrates it)");
        return 1;
    }
    if (!state_allowed(s, instance, "fmi3DoStep", PHASE_BIT(PHASE_STEPPING),
                       " (enter step mode first: fmi3EnterStepMode)", message))
        return 1;
#endif
    if (!(isfinite(h) && h > 0)) {
        Text *text = message_begin(message, instance);
        text_add(text, "communication step ");
        text_real(text, h);
        text_add(text, " at t = ");
        text_real(text, t);
        text_add(text, " must be positive");
        return 1;
    }
#ifndef HELI_CLOCKED
    model_step(&s->model, t, h);   /* (clocked: the clock's activations advance the model) */
#endif
    s->time = t + h;
    return 0;
}

#ifdef HELI_EVENT_MODES
int state_allowed(const BlockState *s, const char *instance, const char *call,
                  unsigned phases, const char *why, Message *message)
{
    if (phases & PHASE_BIT(s->phase)) return 1;
    wrong_phase(s, instance, call, message);
    if (why) text_add(&message->text, why);
    return 0;
}
#endif

#ifdef HELI_MODEL_EXCHANGE
#define EVENT_OR_CONTINUOUS (PHASE_BIT(PHASE_EVENT) | PHASE_BIT(PHASE_CONTINUOUS))

/* 1 if the instance is a model-exchange one in one of `phases`, else 0 with the message. */
static int exchange_allowed(const BlockState *s, const char *instance, const char *call,
                            unsigned phases, Message *message)
{
    if (!s->exchange) {
        Text *t = message_begin(message, instance);
        text_add(t, call);
        text_add(t, " is for model-exchange instances; this is a co-simulation instance");
        return 0;
    }
    return state_allowed(s, instance, call, phases, NULL, message);
}

int state_enter_event_mode(BlockState *s, const char *instance, const char *call,
                           Message *message)
{
    if (!exchange_allowed(s, instance, call, EVENT_OR_CONTINUOUS, message)) return 1;
    s->phase = PHASE_EVENT;
    return 0;
}

int state_enter_continuous(BlockState *s, const char *instance, const char *call,
                           Message *message)
{
    if (!exchange_allowed(s, instance, call, PHASE_BIT(PHASE_EVENT), message)) return 1;
    s->phase = PHASE_CONTINUOUS;
    return 0;
}

int state_set_time(BlockState *s, const char *instance, const char *call, double time,
                   Message *message)
{
    if (!exchange_allowed(s, instance, call, EVENT_OR_CONTINUOUS, message)) return 1;
    if (!isfinite(time)) {
        Text *t = message_begin(message, instance);
        text_add(t, call);
        text_add(t, ": the time ");
        text_real(t, time);
        text_add(t, " is not finite");
        return 1;
    }
    s->time = s->model.time = time;
    return 0;
}

int state_set_states(BlockState *s, const char *instance, const char *call,
                     const double *x, size_t n, Message *message)
{
    if (!exchange_allowed(s, instance, call, EVENT_OR_CONTINUOUS, message) ||
        !state_vector_ready(s, instance, call, n, N_CONTINUOUS_STATES, message))
        return 1;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) {
            Text *t = message_begin(message, instance);
            text_add(t, call);
            text_add(t, ": state ");
            text_unsigned(t, i);
            text_add(t, " = ");
            text_real(t, x[i]);
            text_add(t, " is not finite");
            return 1;
        }
    model_set_states(&s->model, x);
    return 0;
}

int state_event_update(BlockState *s, const char *instance, const char *call, int *changed,
                       Message *message)
{
    if (!exchange_allowed(s, instance, call, PHASE_BIT(PHASE_EVENT), message)) return 1;
    *changed = model_event_update(&s->model);
    return 0;
}

int state_vector_ready(const BlockState *s, const char *instance, const char *call,
                       size_t n, size_t expected, Message *message)
{
    if (s->phase == PHASE_INSTANTIATED) {
        wrong_phase(s, instance, call, message);
        return 0;
    }
    if (n != expected) {
        Text *t = message_begin(message, instance);
        text_add(t, call);
        text_add(t, ": asked for ");
        text_unsigned(t, n);
        text_add(t, " values; the FMU has ");
        text_unsigned(t, expected);
        return 0;
    }
    return 1;
}
#endif

#ifdef HELI_CLOCKED
void state_hold_outputs(BlockState *s)
{
    for (int i = 0; i < N_REAL_OUTPUTS; i++) model_output(&s->model, OUTPUT_VRS[i], &s->held[i]);
}

void state_activate(BlockState *s, double t)
{
    state_hold_outputs(s);
    model_step(&s->model, t, s->interval);
    s->time = t;
    s->clock_active = 0;
}

double state_tick_time(const BlockState *s)
{
    double k = floor((s->time - s->start) / s->interval + 0.5);
    return s->start + k * s->interval;
}

int state_set_interval(BlockState *s, const char *instance, double interval,
                       Message *message)
{
    if (!state_allowed(s, instance, "fmi3SetIntervalDecimal", PHASE_BIT(PHASE_INITIALIZATION),
                       " (the interval of clock '" SAMPLE_NAME "' is fixed: set it in "
                       "initialisation mode)", message))
        return 1;
    if (!(isfinite(interval) && interval > 0)) {
        Text *t = message_begin(message, instance);
        text_add(t, "fmi3SetIntervalDecimal: the interval of clock '" SAMPLE_NAME "' = ");
        text_real(t, interval);
        text_add(t, " must be finite and > 0");
        return 1;
    }
    s->interval = interval;
    return 0;
}
#endif

int location_is_local(const char *uri)
{
    if (!uri || !*uri) return 1;
#ifdef _WIN32
    /* a drive's absolute path, C:\ or C:/ (the FMI 3.0 resource path a Windows tool gives) */
    if (!uri_is_file_uri(uri) && ((uri[0] >= 'A' && uri[0] <= 'Z') ||
                                  (uri[0] >= 'a' && uri[0] <= 'z')) &&
        uri[1] == ':' && (uri[2] == '\\' || uri[2] == '/'))
        return 1;
#endif
    const char *path = uri_path_part(uri);       /* (fmus/common/forward/uri.c) */
    return path && *path == '/';
}
