/* SPDX-License-Identifier: Zlib */
#include <stdio.h>
#include "pepfap.h"
/* The six lab presets through pep_to_fap() (fixed point), as a .fap file in the lab file's order. */
int main(void)
{
    static const pepfap_expression_id_t ids[7] = {PEPFAP_EXPR_ANGER, PEPFAP_EXPR_DISGUST, PEPFAP_EXPR_FEAR,
        PEPFAP_EXPR_SADNESS, PEPFAP_EXPR_SURPRISE, PEPFAP_EXPR_JOY, PEPFAP_EXPR_NEUTRAL};
    unsigned k, n;
    printf("2.1 pepfap-variant-tables 25 7\n");
    for (k = 0; k < 7; k++) {
        pepfap_pep_frame_t pep;
        pepfap_fap_frame_t f;
        if (pepfap_expression_pep(ids[k], PEPFAP_Q14_ONE, &pep) < 0 || pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &f) < 0)
            return 1;
        for (n = 1; n <= PEPFAP_NUM_FAPS; n++)
            printf("%d ", n >= 3 ? 1 : 0);
        printf("\n%u", k);
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
            printf(" %ld", (long)f.value[n - 1]);
        printf("\n");
    }
    return 0;
}
