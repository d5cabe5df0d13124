/* SPDX-License-Identifier: Zlib */
/* Shared PEP command-line options (see pepargs.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pepargs.h"

void pepargs_init(pepargs_t *a)
{
    memset(a, 0, sizeof *a);
    a->options = PEPFAP_DEFAULT_OPTIONS;
    snprintf(a->source, sizeof a->source, "neutral");
}

/* Every expression compiled in (the paper's, then the user presets of tables/expressions.csv),
 * separated by spaces, wrapped before column 80 after indent spaces. */
static void list_expressions(FILE *out, unsigned indent)
{
    unsigned id, col = indent;
    fprintf(out, "%*s", (int)indent, "");
    for (id = 0; id < pepfap_expression_count(); id++) {
        const char *name = pepfap_expression_name((pepfap_expression_id_t)id);
        unsigned len = (unsigned)strlen(name);
        if (col > indent && col + 1u + len > 79u) {
            fprintf(out, "\n%*s", (int)indent, "");
            col = indent;
        }
        if (col > indent) {
            fputc(' ', out);
            col++;
        }
        fputs(name, out);
        col += len;
    }
    fputc('\n', out);
}

void pepargs_usage(FILE *out)
{
    fputs("  --preset NAME[@I]     an expression at intensity I in [0,1] (default 1):\n"
          "                        the paper's 8, then tables/expressions.csv's presets:\n",
          out);
    list_expressions(out, 24);
    fputs("  --blend A:B:W[@I]     blend of two expressions, (1-W)*A + W*B, W in [0,1]\n"
          "  --pep ID=VALUE        one PEP in [-1,1], repeatable, after the preset; ID 1.1 .. 4.2\n"
          "                        sets both sides, 1.1L/1.1R (PEPs 1.1..2.3) one side and turns\n"
          "                        the symmetry off\n"
          "  --no-symmetry         left and right sides free (Table 3, eq. 3 off)\n"
          "  --no-coupling         no primary-secondary coupling (Table 3, eq. 4 off)\n",
          out);
}

/* decimal text -> Q14 in [lo, hi] (as Q14); 0 or -1 */
static int parse_q14(const char *s, double lo, double hi, pepfap_q14_t *out)
{
    char *end;
    double v;
    /* a plain decimal: strtod would also take leading blanks and hex floats ("0x0.8") */
    if (!s || !*s || !strchr("+-.0123456789", *s) || strpbrk(s, "xX"))
        return -1;
    v = strtod(s, &end);
    if (*end != '\0' || !(v >= lo && v <= hi))
        return -1;
    *out = (pepfap_q14_t)lround(v * 16384.0);
    return 0;
}

static int find_expr(const char *name, size_t len, pepfap_expression_id_t *id)
{
    char buf[32];
    if (len == 0 || len >= sizeof buf)
        return -1;
    memcpy(buf, name, len);
    buf[len] = '\0';
    return pepfap_expression_find(buf, id) == PEPFAP_OK ? 0 : -1;
}

/* "NAME" or "NAME@I" -> id, intensity */
static int split_intensity(const char *s, size_t *name_len, pepfap_q14_t *intensity)
{
    const char *at = strchr(s, '@');
    *intensity = PEPFAP_Q14_ONE;
    if (!at) {
        *name_len = strlen(s);
        return 0;
    }
    *name_len = (size_t)(at - s);
    return parse_q14(at + 1, 0.0, 1.0, intensity);
}

static int bad(const char *cmd, const char *opt, const char *val, const char *why)
{
    if (val)
        fprintf(stderr, "pepfap %s: %s %s: %s\n", cmd, opt, val, why);
    else
        fprintf(stderr, "pepfap %s: %s %s\n", cmd, opt, why);
    return -1;
}

/* One line, naming every expression compiled in. */
static int unknown_expression(const char *cmd, const char *opt, const char *val)
{
    unsigned id;
    fprintf(stderr, "pepfap %s: %s %s: unknown expression (known:", cmd, opt, val);
    for (id = 0; id < pepfap_expression_count(); id++)
        fprintf(stderr, " %s", pepfap_expression_name((pepfap_expression_id_t)id));
    fputs(")\n", stderr);
    return -1;
}

static int set_base(pepargs_t *a, const char *cmd, const char *opt, const char *val)
{
    pepfap_q14_t intensity;
    size_t len;
    if (a->have_base)
        return bad(cmd, opt, val, "only one --preset or --blend");
    a->have_base = 1;
    if (strcmp(opt, "--preset") == 0) {
        pepfap_expression_id_t id;
        if (split_intensity(val, &len, &intensity) != 0)
            return bad(cmd, opt, val, "intensity must be a number in [0, 1]");
        if (find_expr(val, len, &id) != 0)
            return unknown_expression(cmd, opt, val);
        if (pepfap_expression_pep(id, intensity, &a->pep) < 0)
            return bad(cmd, opt, val, "internal error");
    } else {
        pepfap_expression_id_t ea, eb;
        pepfap_q14_t w;
        const char *c1 = strchr(val, ':'), *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
        char wbuf[32];
        const char *at;
        if (!c1 || !c2)
            return bad(cmd, opt, val, "expected A:B:W[@INTENSITY]");
        if (find_expr(val, (size_t)(c1 - val), &ea) != 0 || find_expr(c1 + 1, (size_t)(c2 - c1 - 1), &eb) != 0)
            return unknown_expression(cmd, opt, val);
        at = strchr(c2 + 1, '@');
        len = at ? (size_t)(at - c2 - 1) : strlen(c2 + 1);
        if (len == 0 || len >= sizeof wbuf)
            return bad(cmd, opt, val, "weight must be a number in [0, 1]");
        memcpy(wbuf, c2 + 1, len);
        wbuf[len] = '\0';
        if (parse_q14(wbuf, 0.0, 1.0, &w) != 0)
            return bad(cmd, opt, val, "weight must be a number in [0, 1]");
        intensity = PEPFAP_Q14_ONE;
        if (at && parse_q14(at + 1, 0.0, 1.0, &intensity) != 0)
            return bad(cmd, opt, val, "intensity must be a number in [0, 1]");
        if (pepfap_expression_blend(ea, eb, w, intensity, &a->pep) < 0)
            return bad(cmd, opt, val, "internal error");
    }
    snprintf(a->source, sizeof a->source, "%s%s", strcmp(opt, "--blend") == 0 ? "blend " : "", val);
    return 0;
}

static int add_pep(pepargs_t *a, const char *cmd, const char *val)
{
    const char *eq = strchr(val, '=');
    char id[8];
    size_t len;
    int i, side = 0, found = -1;
    pepfap_q14_t v;
    if (!eq || eq == val || (len = (size_t)(eq - val)) >= sizeof id)
        return bad(cmd, "--pep", val, "expected ID=VALUE, e.g. 1.1=0.5 or 2.1L=-1");
    memcpy(id, val, len);
    id[len] = '\0';
    if (len == 4 && (id[3] == 'L' || id[3] == 'l' || id[3] == 'R' || id[3] == 'r')) {
        side = (id[3] == 'L' || id[3] == 'l') ? 1 : 2;
        id[3] = '\0';
    }
    for (i = 0; i < PEPFAP_NUM_PEPS; i++)
        if (strcmp(id, pepfap_pep_label((pepfap_pep_id_t)i)) == 0)
            found = i;
    if (found < 0)
        return bad(cmd, "--pep", val, "unknown PEP (1.1 1.2 1.3 2.1 2.2 2.3 3.1 3.2 3.3 3.4 4.1 4.2)");
    if (side && found >= PEPFAP_NUM_SIDED_PEPS)
        return bad(cmd, "--pep", val, "only PEPs 1.1 .. 2.3 have a left and a right side");
    if (parse_q14(eq + 1, -1.0, 1.0, &v) != 0)
        return bad(cmd, "--pep", val, "value must be a number in [-1, 1]");
    if (a->nset == (int)(sizeof a->set / sizeof a->set[0]))
        return bad(cmd, "--pep", val, "too many --pep options");
    a->set[a->nset].id = found;
    a->set[a->nset].side = side;
    a->set[a->nset].v = v;
    a->nset++;
    if (side)
        a->sided_pep_used = 1;
    return 0;
}

int pepargs_parse(pepargs_t *a, int argc, char **argv, int *i, const char *cmd)
{
    static const char *const valued[] = {"--preset", "--blend", "--pep"};
    const char *arg = argv[*i];
    size_t k;
    if (strcmp(arg, "--no-symmetry") == 0) {
        a->options &= ~(unsigned)PEPFAP_SYMMETRY;
        return 1;
    }
    if (strcmp(arg, "--no-coupling") == 0) {
        a->options &= ~(unsigned)PEPFAP_COUPLING;
        return 1;
    }
    for (k = 0; k < sizeof valued / sizeof valued[0]; k++) {
        size_t n = strlen(valued[k]);
        const char *val;
        if (strncmp(arg, valued[k], n) != 0 || (arg[n] != '\0' && arg[n] != '='))
            continue;
        if (arg[n] == '=') {
            val = arg + n + 1;
        } else {
            if (*i + 1 >= argc)
                return bad(cmd, valued[k], NULL, "needs a value");
            val = argv[++*i];
        }
        if (k < 2)
            return set_base(a, cmd, valued[k], val) == 0 ? 1 : -1;
        return add_pep(a, cmd, val) == 0 ? 1 : -1;
    }
    return 0;
}

int pepargs_finish(pepargs_t *a, const char *cmd)
{
    int k;
    (void)cmd;
    if (a->sided_pep_used)
        a->options &= ~(unsigned)PEPFAP_SYMMETRY;
    for (k = 0; k < a->nset; k++) {
        int id = a->set[k].id;
        if (a->set[k].side != 2)
            a->pep.value[id] = a->set[k].v;
        if (id < PEPFAP_NUM_SIDED_PEPS && a->set[k].side != 1)
            a->pep.right[id] = a->set[k].v;
    }
    if (a->nset && !a->have_base)
        snprintf(a->source, sizeof a->source, "custom");
    else if (a->nset)
        strncat(a->source, " + --pep", sizeof a->source - strlen(a->source) - 1);
    return 0;
}
