/* libFuzzer target: the fuzzer's bytes become one input row (21 values, read as
 * doubles and converted, so NaN, Inf, subnormals and huge values all occur); every
 * public function runs on it under ASan/UBSan and the contract checks in exercise.h.
 * Build and run: .ci/fuzz.sh (clang -fsanitize=fuzzer,address,undefined). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "exercise.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    double raw[KG_ROW];
    kg_real row[KG_ROW];
    int statuses[KG_NFUNC];
    size_t i;
    memset(raw, 0, sizeof raw);
    memcpy(raw, data, size < sizeof raw ? size : sizeof raw);
    for (i = 0; i < KG_ROW; ++i) {
        /* Mostly near the workspace: small byte patterns map to plausible values. */
        row[i] = (kg_real)raw[i];
    }
    kg_exercise(row, statuses);
    return 0;
}
