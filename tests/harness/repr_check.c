/* Reads doubles as 16 hex digits (their IEEE bits), one a line, and writes each as the
 * native FMUs' text_real writes it (fmus/common/native/text.c), one a line. */
#include <stdio.h>
#include <stdlib.h>
#include "text.h"

int main(void)
{
    char line[64], buf[64];
    Text t;
    while (fgets(line, sizeof line, stdin)) {
        unsigned long long bits = strtoull(line, NULL, 16);
        double value;
        copy_bytes(&value, &bits, sizeof value);
        text_start(&t, buf, sizeof buf);
        text_real(&t, value);
        puts(buf);
    }
    return 0;
}
