/* The parameter messages of fmus/common/model.py (ParameterError, require_ordered), word
 * for word, for the models' validate functions (model_interface.h). */
#include "model_interface.h"

static int invalid_prefix(Text *why, const char *name)
{
    text_add(why, "parameter '");
    text_add(why, name);
    text_add(why, "' = ");
    return 1;
}

static int invalid_rule(Text *why, const char *rule)
{
    text_add(why, " is invalid: ");
    text_add(why, rule);
    return 1;
}

int parameter_invalid_real(Text *why, const char *name, double value, const char *rule)
{
    invalid_prefix(why, name);
    text_real(why, value);
    return invalid_rule(why, rule);
}

int parameter_invalid_int(Text *why, const char *name, long value, const char *rule)
{
    invalid_prefix(why, name);
    text_int(why, value);
    return invalid_rule(why, rule);
}

int parameters_out_of_order(Text *why, const char *low, double lo, const char *high,
                            double hi)
{
    text_add(why, "parameters '");
    text_add(why, low);
    text_add(why, "' = ");
    text_real(why, lo);
    text_add(why, " and '");
    text_add(why, high);
    text_add(why, "' = ");
    text_real(why, hi);
    text_add(why, " are out of order: ");
    text_add(why, low);
    text_add(why, " must be below ");
    text_add(why, high);
    return 1;
}
