/* What an instance of a native block does, whatever the FMI version (instance.h). */
#include <math.h>
#include "instance.h"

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

int state_get_real(BlockState *s, unsigned vr, double *value)
{
    Model *m = &s->model;
    const char *name;
    double *var;
    if (model_output(m, vr, value)) return 1;
    if (!(var = real_input(m, vr, &name)) && !(var = real_parameter(m, vr))) return 0;
    *value = *var;
    return 1;
}

static const char *const PHASE_NAMES[] = {
    "after instantiation (before initialisation mode)", "in initialisation mode",
    "in step mode", "after terminate (reset the instance first)"};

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
    if (s->phase != PHASE_STEPPING) return wrong_phase(s, instance, call, message);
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
    s->phase = PHASE_STEPPING;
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
    if (!(isfinite(h) && h > 0)) {
        Text *text = message_begin(message, instance);
        text_add(text, "communication step ");
        text_real(text, h);
        text_add(text, " at t = ");
        text_real(text, t);
        text_add(text, " must be positive");
        return 1;
    }
    model_step(&s->model, t, h);
    s->time = t + h;
    return 0;
}

int location_is_local(const char *uri)
{
    const char *p = uri;
    if (!uri || !*uri) return 1;
    if (text_starts_with(p, "file:")) {
        p += 5;
        if (text_starts_with(p, "//")) {
            p += 2;
            if (text_starts_with(p, "localhost/")) p += 9;
            else if (*p != '/') return 0;        /* a remote host */
        }
        return *p == '/';
    }
#ifdef _WIN32
    /* a drive's absolute path, C:\ or C:/ (the FMI 3.0 resource path a Windows tool gives) */
    if (((p[0] >= 'A' && p[0] <= 'Z') || (p[0] >= 'a' && p[0] <= 'z')) && p[1] == ':' &&
        (p[2] == '\\' || p[2] == '/'))
        return 1;
#endif
    for (const char *q = p; *q && *q != '/'; q++)
        if (q[0] == ':' && q[1] == '/' && q[2] == '/') return 0;   /* http:// and the like */
    return *p == '/';
}
