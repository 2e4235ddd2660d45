/* Sanitizer driver: reads rows of KG_ROW numbers from stdin (strtod: nan, inf, 1e308
 * are all fine), runs every public function on each (exercise.h checks the contract)
 * and prints the statuses, one line per row. tests/test_c_sanitize.py builds it with
 * -fsanitize=address,undefined and compares the statuses with the ctypes build. */
#include <stdio.h>
#include <stdlib.h>

#include "exercise.h"

int main(void)
{
    char word[64];
    kg_real row[KG_ROW];
    int statuses[KG_NFUNC], n = 0, i;
    while (scanf("%63s", word) == 1) {
        row[n++] = (kg_real)strtod(word, 0);
        if (n == KG_ROW) {
            kg_exercise(row, statuses);
            for (i = 0; i < KG_NFUNC; ++i) {
                printf(i ? " %d" : "%d", statuses[i]);
            }
            printf("\n");
            n = 0;
        }
    }
    return 0;
}
