/* SPDX-License-Identifier: Zlib */
/* Names for hosts: FAPs, directions, units, PEPs, expressions. All texts live in this object
 * (from the tables/ CSV files via the generated pepfap_tables.h), so firmware that never asks for a name
 * links none of them. */
#define PEPFAP_TABLES_WANT_NAMES
#include "pepfap.h"
#include "pepfap_tables.h"

/* ASCII-only case folding; the library has no locale. */
static int same_name(const char *a, const char *b)
{
    for (;; a++, b++) {
        unsigned ca = (unsigned char)*a, cb = (unsigned char)*b;
        if (ca >= 'A' && ca <= 'Z')
            ca += 'a' - 'A';
        if (cb >= 'A' && cb <= 'Z')
            cb += 'a' - 'A';
        if (ca != cb)
            return 0;
        if (ca == 0)
            return 1;
    }
}

const char *pepfap_fap_name(unsigned n)
{
    return n >= 1u && n <= PEPFAP_NUM_FAPS ? pepfap_tab_fap_name[n - 1u] : NULL;
}

const char *pepfap_fap_direction(unsigned n)
{
    return n >= 1u && n <= PEPFAP_NUM_FAPS ? pepfap_tab_fap_direction[n - 1u] : NULL;
}

const char *pepfap_unit_name(pepfap_unit_t unit)
{
    return (unsigned)unit <= (unsigned)PEPFAP_UNIT_AU ? pepfap_tab_unit_name[unit] : "?";
}

unsigned pepfap_fap_by_name(const char *name)
{
    unsigned n;
    if (!name)
        return 0;
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++)
        if (same_name(name, pepfap_tab_fap_name[n - 1u]))
            return n;
    return 0;
}

const char *pepfap_pep_label(pepfap_pep_id_t id)
{
    return (unsigned)id < PEPFAP_NUM_PEPS ? pepfap_tab_pep_label[id] : NULL;
}

const char *pepfap_pep_meaning(pepfap_pep_id_t id)
{
    return (unsigned)id < PEPFAP_NUM_PEPS ? pepfap_tab_pep_meaning[id] : NULL;
}

const char *pepfap_expression_name(pepfap_expression_id_t id)
{
    return (unsigned)id < PEPFAP_EXPR_TABLE_COUNT ? pepfap_tab_expr_name[id] : NULL;
}

pepfap_err_t pepfap_expression_find(const char *name, pepfap_expression_id_t *id)
{
    unsigned i;
    if (!name || !id)
        return PEPFAP_ERR_NULL;
    for (i = 0; i < PEPFAP_EXPR_TABLE_COUNT; i++)
        if (same_name(name, pepfap_tab_expr_name[i])) {
            *id = (pepfap_expression_id_t)i;
            return PEPFAP_OK;
        }
    return PEPFAP_ERR_NOT_FOUND;
}
