/* SPDX-License-Identifier: Zlib */
/*
 * gen_tables: turns the CSV tables of tables/ into the library's const C arrays.
 *
 *   gen_tables TABLE_DIR OUT_DIR [INC_DIR]   reads the CSV files of TABLE_DIR, writes
 *                       OUT_DIR/pepfap_tables.c and OUT_DIR/pepfap_tables.h (internal) and
 *                       INC_DIR/pepfap_expression_names.h (public; INC_DIR defaults to OUT_DIR)
 *
 * Data only: how a target places and reads the tables (PEPFAP_FLASH, PEPFAP_RD_*) is the
 * hand-written include/pepfap_port.h, which the generated header includes.
 *
 * Host program, C99 + libc only. Every number is parsed as exact decimal text (no floating
 * point), so the output is the same on every host. Decimal fractions become Q14 by rounding to
 * nearest, ties away from zero. Any malformed row, out-of-range number or inconsistency stops
 * the generator with "FILE:LINE: message" and exit status 1, so a bad table never builds.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NUM_FAPS 68
#define NUM_PEPS 12
#define NUM_SIDED 6
#define NUM_INST (NUM_PEPS + NUM_SIDED) /* PEP ids 0..11 (left/single), 12..17 right of 0..5 */
#define MAX_DEPS 64
#define MAX_COUPLINGS 16
#define NUM_PAPER_EXPR 8 /* rows 0..7: neutral + paper Table 4, fixed (pepfap_expression_id_t) */
/* Rows 8.. are user presets. 127 in all at most: every id must fit pepfap_expression_id_t whatever
 * integer type the compiler picks for it (arm-none-eabi uses short enums: a signed or unsigned char). */
#define MAX_EXPR 127
#define EXPR_NAME_MAX 23 /* characters; the editor's export names are at most 15 */
#define MAX_FIELDS 20
#define KEY_LIMIT 131071L /* |t| * 16384 must fit int32 */

static const char *cur_file;
static int cur_line;

static void die(const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s:%d: ", cur_file ? cur_file : "gen_tables", cur_line);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    exit(1);
}

/* ---- CSV reading: '#' lines and blank lines skipped, first data line is the header ---------- */
typedef struct {
    FILE *f;
    int header_done;
    char line[1024];
    char *field[MAX_FIELDS];
    int nfields;
} csv_t;

static void csv_open(csv_t *c, const char *dir, const char *name)
{
    static char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    memset(c, 0, sizeof *c);
    c->f = fopen(path, "r");
    cur_file = path;
    cur_line = 0;
    if (!c->f)
        die("cannot open");
}

/* Splits the next data row into fields. The last column (source) takes the rest of the line,
 * commas included. Returns 0 at end of file. */
static int csv_row(csv_t *c, int ncols)
{
    for (;;) {
        char *p;
        size_t n;
        if (!fgets(c->line, sizeof c->line, c->f))
            return 0;
        cur_line++;
        n = strlen(c->line);
        if (n && c->line[n - 1] != '\n' && !feof(c->f))
            die("line too long");
        while (n && (c->line[n - 1] == '\n' || c->line[n - 1] == '\r'))
            c->line[--n] = '\0';
        p = c->line;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '\0' || *p == '#')
            continue;
        c->nfields = 0;
        while (c->nfields < ncols - 1) {
            char *comma = strchr(p, ',');
            if (!comma)
                break;
            *comma = '\0';
            c->field[c->nfields++] = p;
            p = comma + 1;
        }
        c->field[c->nfields++] = p;
        if (c->nfields != ncols)
            die("expected %d columns, found %d", ncols, c->nfields);
        if (!c->header_done) {
            c->header_done = 1;
            continue;
        }
        return 1;
    }
}

static long parse_int(const char *s, long lo, long hi, const char *what)
{
    char *end;
    long v;
    if (*s == '\0')
        die("%s: empty", what);
    v = strtol(s, &end, 10);
    if (*end != '\0')
        die("%s: '%s' is not an integer", what, s);
    if (v < lo || v > hi)
        die("%s: %ld outside [%ld, %ld]", what, v, lo, hi);
    return v;
}

/* Exact decimal "[-]D[.DDDD]" -> Q14, rounded to nearest, ties away from zero. */
static long parse_q14(const char *s, const char *what)
{
    const char *p = s;
    int neg = 0, frac_digits = 0, any = 0;
    long long num = 0, den = 1, q;
    if (*p == '-' || *p == '+')
        neg = (*p++ == '-');
    for (; *p >= '0' && *p <= '9'; p++, any = 1)
        if ((num = num * 10 + (*p - '0')) > 1) /* also keeps long text from overflowing num */
            die("%s: %s outside [-1, 1]", what, s);
    if (*p == '.')
        for (p++; *p >= '0' && *p <= '9'; p++, any = 1) {
            if (++frac_digits > 8)
                die("%s: '%s' has too many decimals", what, s);
            num = num * 10 + (*p - '0');
            den *= 10;
        }
    if (*p != '\0' || !any)
        die("%s: '%s' is not a decimal number", what, s);
    if (num > den) /* exact: 1.00001 is outside too, though it rounds to 16384 */
        die("%s: %s outside [-1, 1]", what, s);
    q = (num * 16384 * 2 + den) / (2 * den); /* round half up on the magnitude */
    return neg ? -(long)q : (long)q;
}

/* "1.1" .. "4.2" -> 0..11 */
static const char *const pep_labels[NUM_PEPS] = {"1.1", "1.2", "1.3", "2.1", "2.2", "2.3",
                                                  "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"};
static int parse_pep(const char *s)
{
    int i;
    for (i = 0; i < NUM_PEPS; i++)
        if (strcmp(s, pep_labels[i]) == 0)
            return i;
    die("unknown PEP '%s'", s);
    return -1;
}

/* side "L"/"R"/"-" of PEP pep -> instance index */
static int parse_inst(int pep, const char *side)
{
    int sided = pep < NUM_SIDED;
    if (sided && strcmp(side, "L") == 0)
        return pep;
    if (sided && strcmp(side, "R") == 0)
        return NUM_PEPS + pep;
    if (!sided && strcmp(side, "-") == 0)
        return pep;
    die("side '%s' is wrong for PEP %s (sided PEPs 1.1-2.3 take L or R, the others -)", side,
        pep_labels[pep]);
    return -1;
}

/* ---- the data ------------------------------------------------------------------------------- */
static char fap_name[NUM_FAPS + 1][32];
static char fap_dir[NUM_FAPS + 1][32];
static int fap_unit[NUM_FAPS + 1], fap_unidir[NUM_FAPS + 1], fap_group[NUM_FAPS + 1];
static long fap_qp[NUM_FAPS + 1], fap_intra[NUM_FAPS + 1], fap_inter[NUM_FAPS + 1];

static char pep_pos[NUM_PEPS][80], pep_neg[NUM_PEPS][80];

static int key_fap[NUM_INST];
static long key_plus[NUM_INST], key_minus[NUM_INST];

typedef struct {
    int inst, fap;
    long apos, aneg;
} dep_t;
static dep_t deps[MAX_DEPS];
static int ndeps;

static int cpl_pri[MAX_COUPLINGS], cpl_sec[MAX_COUPLINGS], ncpl;
static long cpl_coef[MAX_COUPLINGS];

static char expr_name[MAX_EXPR][EXPR_NAME_MAX + 1];
static long expr_pep[MAX_EXPR][NUM_PEPS];
static int nexpr;
/* The order of pepfap_expression_id_t in include/pepfap.h */
static const char *const paper_expr_names[NUM_PAPER_EXPR] = {"neutral", "joy",  "disgust",  "anger",
                                                             "sadness", "fear", "surprise", "anxiety"};

static const char *const unit_names[] = {"NONE", "IRISD", "ES", "ENS", "MNS", "MW", "AU"};

static void read_fap_table(const char *dir)
{
    csv_t c;
    int n = 0, expect = 1;
    unsigned u;
    csv_open(&c, dir, "fap_table.csv");
    while (csv_row(&c, 10)) {
        n = (int)parse_int(c.field[0], 1, NUM_FAPS, "fap");
        if (n != expect)
            die("FAP %d out of order (expected %d)", n, expect);
        expect++;
        if (strlen(c.field[1]) >= sizeof fap_name[0] || strlen(c.field[4]) >= sizeof fap_dir[0])
            die("name or direction too long");
        strcpy(fap_name[n], c.field[1]);
        strcpy(fap_dir[n], c.field[4]);
        fap_unit[n] = -1;
        for (u = 0; u < sizeof unit_names / sizeof unit_names[0]; u++)
            if (strcmp(c.field[2], unit_names[u]) == 0)
                fap_unit[n] = (int)u;
        if (fap_unit[n] < 0)
            die("unknown unit '%s'", c.field[2]);
        if (strcmp(c.field[3], "U") == 0)
            fap_unidir[n] = 1;
        else if (strcmp(c.field[3], "B") == 0 || strcmp(c.field[3], "-") == 0)
            fap_unidir[n] = 0;
        else
            die("ub must be U, B or -");
        fap_group[n] = (int)parse_int(c.field[5], 1, 10, "group");
        fap_qp[n] = parse_int(c.field[6], 1, 65535, "qp");
        fap_intra[n] = parse_int(c.field[7], 0, 65535, "intra_range");
        fap_inter[n] = parse_int(c.field[8], 0, 65535, "inter_range");
        if (fap_intra[n] % 60 != 0)
            die("intra_range %ld is not a multiple of 60", fap_intra[n]);
        if (fap_intra[n] * fap_qp[n] > 2147483647L / 2)
            die("intra_range * qp too large");
    }
    if (expect != NUM_FAPS + 1)
        die("expected %d FAPs, found %d", NUM_FAPS, expect - 1);
    fclose(c.f);
}

static void read_peps(const char *dir)
{
    csv_t c;
    int expect = 0;
    csv_open(&c, dir, "peps.csv");
    while (csv_row(&c, 5)) {
        int p = parse_pep(c.field[0]);
        if (p != expect++)
            die("PEP %s out of order", c.field[0]);
        if (parse_int(c.field[1], 0, 1, "sided") != (p < NUM_SIDED))
            die("PEPs 1.1 .. 2.3 and only they are sided");
        if (strlen(c.field[2]) >= sizeof pep_pos[0] || strlen(c.field[3]) >= sizeof pep_neg[0])
            die("meaning too long");
        strcpy(pep_pos[p], c.field[2]);
        strcpy(pep_neg[p], c.field[3]);
    }
    if (expect != NUM_PEPS)
        die("expected %d PEPs", NUM_PEPS);
    fclose(c.f);
}

static void read_keys(const char *dir)
{
    csv_t c;
    int i;
    csv_open(&c, dir, "pep_keys.csv");
    while (csv_row(&c, 6)) {
        int p = parse_pep(c.field[0]);
        int inst = parse_inst(p, c.field[1]);
        int f = (int)parse_int(c.field[2], 3, NUM_FAPS, "key_fap");
        long lim = fap_intra[f] * fap_qp[f];
        if (key_fap[inst])
            die("second key row for PEP %s side %s", c.field[0], c.field[1]);
        key_fap[inst] = f;
        key_plus[inst] = parse_int(c.field[3], -KEY_LIMIT, KEY_LIMIT, "t_plus");
        key_minus[inst] = parse_int(c.field[4], -KEY_LIMIT, KEY_LIMIT, "t_minus");
        if (labs(key_plus[inst]) > lim || labs(key_minus[inst]) > lim)
            die("extreme beyond the FAP %d limit %ld", f, lim);
        if (fap_unidir[f] && (key_plus[inst] < 0 || key_minus[inst] < 0))
            die("FAP %d is unidirectional: extremes must be >= 0", f);
    }
    for (i = 0; i < NUM_INST; i++)
        if (!key_fap[i])
            die("no key row for PEP %s side %s", pep_labels[i % NUM_PEPS],
                i >= NUM_PEPS ? "R" : (i < NUM_SIDED ? "L" : "-"));
    fclose(c.f);
}

static void read_alphas(const char *dir)
{
    csv_t c;
    int i;
    csv_open(&c, dir, "pep_alphas.csv");
    while (csv_row(&c, 6)) {
        int p = parse_pep(c.field[0]);
        int inst = parse_inst(p, c.field[1]);
        int f = (int)parse_int(c.field[2], 3, NUM_FAPS, "fap");
        if (ndeps == MAX_DEPS)
            die("too many rows");
        if (f == key_fap[inst])
            die("FAP %d is the key FAP of this PEP", f);
        for (i = 0; i < ndeps; i++)
            if (deps[i].inst == inst && deps[i].fap == f)
                die("FAP %d listed twice", f);
        deps[ndeps].inst = inst;
        deps[ndeps].fap = f;
        deps[ndeps].apos = parse_q14(c.field[3], "alpha_key_pos");
        deps[ndeps].aneg = parse_q14(c.field[4], "alpha_key_neg");
        ndeps++;
    }
    fclose(c.f);
}

static void read_coupling(const char *dir)
{
    csv_t c;
    csv_open(&c, dir, "coupling.csv");
    while (csv_row(&c, 5)) {
        int a = parse_pep(c.field[0]), b = parse_pep(c.field[1]);
        long coef = parse_q14(c.field[2], "coef");
        if (ncpl == MAX_COUPLINGS)
            die("too many couplings");
        if (coef < 0)
            die("coef must be in [0, 1]; the sign goes into the sign column");
        if ((a < NUM_SIDED) != (b < NUM_SIDED))
            die("a coupling joins two sided or two single PEPs");
        if (a == b)
            die("a PEP cannot drive itself");
        if (strcmp(c.field[3], "+") == 0)
            cpl_coef[ncpl] = coef;
        else if (strcmp(c.field[3], "-") == 0)
            cpl_coef[ncpl] = -coef;
        else
            die("sign must be + or -");
        cpl_pri[ncpl] = a;
        cpl_sec[ncpl] = b;
        ncpl++;
    }
    fclose(c.f);
    /* The converter applies every coupling to the user's primaries in one pass; that equals
     * the paper's rule only if no secondary is also a primary (no chains). */
    {
        int i, j;
        for (i = 0; i < ncpl; i++)
            for (j = 0; j < ncpl; j++)
                if (cpl_sec[i] == cpl_pri[j])
                    die("PEP %s is both a secondary and a primary (chains are not supported)",
                        pep_labels[cpl_sec[i]]);
    }
}

/* Rows 0..7 are the paper's, by name, in pepfap_expression_id_t order; every further row is a user
 * preset with the next id. Names: [a-z][a-z0-9_]*, unique (the library looks them up ignoring
 * case; the CLI and the serial demo's script take them as single tokens). */
static void read_expressions(const char *dir)
{
    csv_t c;
    int k;
    csv_open(&c, dir, "expressions.csv");
    while (csv_row(&c, 3 + NUM_PEPS)) {
        const char *name = c.field[1], *p;
        int id = (int)parse_int(c.field[0], 0, MAX_EXPR - 1, "id");
        if (id != nexpr)
            die("expression id %d out of order (expected %d: ids count up from 0)", id, nexpr);
        if (!name[0] || strlen(name) > EXPR_NAME_MAX)
            die("name '%s': 1 to %d characters", name, EXPR_NAME_MAX);
        for (p = name; *p; p++)
            if (!((*p >= 'a' && *p <= 'z') || (p > name && ((*p >= '0' && *p <= '9') || *p == '_'))))
                die("name '%s': lowercase letters, digits and '_', starting with a letter", name);
        if (id < NUM_PAPER_EXPR && strcmp(name, paper_expr_names[id]) != 0)
            die("row %d must be the paper's '%s' (rows 0..%d are neutral + Table 4 in pepfap_expression_id_t "
                "order; add presets as new rows after them)", id, paper_expr_names[id], NUM_PAPER_EXPR - 1);
        for (k = 0; k < nexpr; k++)
            if (strcmp(name, expr_name[k]) == 0)
                die("name '%s' is already expression %d", name, k);
        if (!c.field[2 + NUM_PEPS][0])
            die("expression '%s': the source column is empty (say where the values come from)", name);
        strcpy(expr_name[id], name);
        for (k = 0; k < NUM_PEPS; k++)
            expr_pep[id][k] = parse_q14(c.field[2 + k], "PEP value");
        nexpr++;
    }
    if (nexpr < NUM_PAPER_EXPR)
        die("expected at least the paper's %d expressions, found %d", NUM_PAPER_EXPR, nexpr);
    fclose(c.f);
}

/* ---- output --------------------------------------------------------------------------------- */
/* Each file is written to NAME.tmp and renamed over NAME only if its content changed: an
 * unchanged table leaves the generated C (and its timestamp) alone, and a reader running in
 * parallel never sees a half-written file. */
static char out_path[1024], tmp_path[1100];

static FILE *create(const char *dir, const char *name)
{
    FILE *f;
    snprintf(out_path, sizeof out_path, "%s/%s", dir, name);
    snprintf(tmp_path, sizeof tmp_path, "%s.tmp", out_path);
    f = fopen(tmp_path, "w");
    cur_file = tmp_path;
    cur_line = 0;
    if (!f)
        die("cannot create");
    return f;
}

static int same_content(const char *a, const char *b)
{
    FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
    int same = fa && fb, ca, cb;
    while (same) {
        ca = getc(fa);
        cb = getc(fb);
        if (ca != cb)
            same = 0;
        else if (ca == EOF)
            break;
    }
    if (fa)
        fclose(fa);
    if (fb)
        fclose(fb);
    return same;
}

static void close_out(FILE *f)
{
    if (ferror(f) || fclose(f) != 0)
        die("write error");
    if (same_content(tmp_path, out_path))
        remove(tmp_path);
    else if (rename(tmp_path, out_path) != 0)
        die("cannot rename to %s", out_path);
}

static const char *banner =
    "/* SPDX-License-Identifier: Zlib */\n"
    "/* GENERATED by tables/gen_tables.c from tables/ (CSV) - do not edit; edit the CSV and run make. */\n";

static void list_u(FILE *f, const char *type, const char *name, const long *v, int n, int first)
{
    int i;
    fprintf(f, "const %s %s[%d] PEPFAP_FLASH = {", type, name, n);
    for (i = 0; i < n; i++)
        fprintf(f, "%s%ld", i == 0 ? "\n    " : (i % 12 ? ", " : ",\n    "), v[first + i]);
    fprintf(f, "\n};\n\n");
}

/* ---- fitted ranges (SPEC.md "Firmware ranges") ---------------------------------------------- */
/* The smallest and the largest value pep_to_fap() can give each FAP, over every PEP input in
 * [-1, 1], with or without symmetry and coupling, after saturation. Derived from the tables by
 * the converter's own arithmetic (src/pep.c):
 * - a coupled PEP lies in [-1, 1] (secondaries are clamped there) and can reach -1, 0 and +1
 *   whatever its primaries are (its own user value is free); no FAP depends on both a primary and
 *   one of its secondaries (checked below), so the PEP instances that drive one FAP vary
 *   independently;
 * - an instance's key FAP is P * t_plus (P >= 0) or |P| * t_minus (P < 0) and a non-key FAP
 *   alpha * key: both monotone in P on each side of 0 (round(a * b / 16384) is monotone in b), so
 *   the extremes of one contribution lie at P = -1, 0 or +1: key t_minus, 0, t_plus; non-key
 *   round(alpha(t) * t / 16384) for t = t_minus, t_plus (alpha chosen by the sign of t), and 0;
 * - contributions to one FAP add, so its extremes are the sums of the contributions' extremes,
 *   then saturated at the FAP's limits (+-intra_range * qp, 0 below for unidirectional FAPs).
 * tests/test_fap_ranges.c checks that no output leaves [fit_min, fit_max] and that both ends are
 * reached. */
static long fit_min[NUM_FAPS + 1], fit_max[NUM_FAPS + 1];

static long gen_q14_mul(long a, long b) /* pepfap_q14_mul() for |a| <= 16384, |b| <= KEY_LIMIT */
{
    long m = (labs(a) * labs(b) + 8192) >> 14;
    return (a < 0) != (b < 0) ? -m : m;
}

static void fit_add(int fap, long v0, long v1)
{
    long lo = v0 < v1 ? v0 : v1, hi = v0 < v1 ? v1 : v0;
    fit_min[fap] += lo < 0 ? lo : 0; /* P = 0 gives 0 */
    fit_max[fap] += hi > 0 ? hi : 0;
}

static void compute_fit(void)
{
    int i, d, c, f, side;
    long lim;
    /* which PEP instances drive each FAP, for the independence check */
    static int drives[NUM_FAPS + 1][NUM_INST];
    cur_file = "pep_alphas.csv + coupling.csv";
    cur_line = 0;
    for (i = 0; i < NUM_INST; i++) {
        fit_add(key_fap[i], key_plus[i], key_minus[i]);
        drives[key_fap[i]][i] = 1;
    }
    for (d = 0; d < ndeps; d++) {
        i = deps[d].inst;
        fit_add(deps[d].fap, gen_q14_mul(key_plus[i] >= 0 ? deps[d].apos : deps[d].aneg, key_plus[i]),
                gen_q14_mul(key_minus[i] >= 0 ? deps[d].apos : deps[d].aneg, key_minus[i]));
        drives[deps[d].fap][i] = 1;
    }
    for (f = 1; f <= NUM_FAPS; f++)
        for (c = 0; c < ncpl; c++)
            for (side = 0; side < 2; side++) {
                int off = side ? NUM_PEPS : 0;
                if (side && cpl_pri[c] >= NUM_SIDED)
                    continue;
                if (drives[f][cpl_pri[c] + off] && drives[f][cpl_sec[c] + off])
                    die("FAP %d depends on PEP %s and on its secondary %s: the fitted range would "
                        "not be exact (extend compute_fit)", f, pep_labels[cpl_pri[c]], pep_labels[cpl_sec[c]]);
            }
    for (f = 3; f <= NUM_FAPS; f++) {
        lim = fap_intra[f] * fap_qp[f];
        if (fit_max[f] > lim)
            fit_max[f] = lim;
        if (fit_min[f] < (fap_unidir[f] ? 0 : -lim))
            fit_min[f] = fap_unidir[f] ? 0 : -lim;
    }
}

static void write_fit_h(FILE *f)
{
    fputs("/* Fitted ranges (tables/gen_tables.c compute_fit(), SPEC.md \"Firmware ranges\"): the extremes\n"
          " * of pep_to_fap() per FAP over every PEP input in [-1, 1], any options, after saturation;\n"
          " * FAP units, index = FAP number - 1; 0 and 0 for a FAP it never sets. */\n"
          "extern const int32_t pepfap_tab_fit_min[68];\n"
          "extern const int32_t pepfap_tab_fit_max[68];\n\n",
          f);
}

static void write_fit_c(FILE *f)
{
    long v[NUM_FAPS];
    int i;
    fputs("/* fitted ranges: extremes of pep_to_fap() (compute_fit()) */\n", f);
    for (i = 0; i < NUM_FAPS; i++)
        v[i] = fit_min[i + 1];
    list_u(f, "int32_t", "pepfap_tab_fit_min", v, NUM_FAPS, 0);
    for (i = 0; i < NUM_FAPS; i++)
        v[i] = fit_max[i + 1];
    list_u(f, "int32_t", "pepfap_tab_fit_max", v, NUM_FAPS, 0);
}

/* ---- pep_to_fap() fast path (src/pep.c, issue 11) -------------------------------------------
 * The FAPs pep_to_fap() sets (always the same set: every key and non-key FAP of Table 2), and
 * those of them whose sum can leave the FAP's saturation range for some input. The bound: PEPs
 * are clamped to [-1, 1]; per instance and sign of P every term has a fixed sign and a magnitude
 * that grows with |P| (key = round(|P| * |t| / 2^14), term = round(|alpha| * |key| / 2^14)), so
 * each term lies between 0 and its value at P = +-1; the sum of a FAP lies between the sums of
 * the per-instance minima and maxima. A FAP whose bounds stay inside [min, max] of
 * pepfap_fap_limits() is never moved by the saturation, so the library skips it. */
static long q14_mul_ref(long a, long b)
{
    long ma = labs(a), mb = labs(b) > KEY_LIMIT ? KEY_LIMIT : labs(b);
    long m = (ma * mb + 8192) >> 14;
    return (a < 0) != (b < 0) ? -m : m;
}

static int pep_sets_fap[NUM_FAPS + 1], pep_sat_fap[NUM_FAPS + 1], npep_sat;

/* The terms of pep_to_fap() per PEP instance i and sign case s (0: P > 0, 1: P < 0), in the order
 * key, then the non-key FAPs in CSV order: terms prog_first[2i+s] .. prog_first[2i+s+1]-1. The
 * key's sign is the extreme's, so every alpha (chosen by the key's sign) and every term's sign is
 * known here: term = sign * round(mag * |key| / 2^14), key = sign * round(|P| * mag / 2^14). A
 * zero extreme has no terms (its key and every term are 0). */
#define MAX_PROG (2 * (NUM_INST + MAX_DEPS))
static int prog_fap[MAX_PROG], prog_neg[MAX_PROG], nprog, prog_first[2 * NUM_INST + 1];
static long prog_mag[MAX_PROG];
static int cterm_sec[2 * MAX_COUPLINGS], cterm_pri[2 * MAX_COUPLINGS], ncterm;
static long cterm_coef[2 * MAX_COUPLINGS];

static void pep_prog_build(void)
{
    int i, s, j;
    for (i = 0; i < NUM_INST; i++)
        for (s = 0; s < 2; s++) {
            long t = s ? key_minus[i] : key_plus[i];
            prog_first[2 * i + s] = nprog;
            if (t == 0)
                continue;
            prog_fap[nprog] = key_fap[i];
            prog_neg[nprog] = t < 0;
            prog_mag[nprog++] = labs(t);
            for (j = 0; j < ndeps; j++)
                if (deps[j].inst == i) {
                    long a = t >= 0 ? deps[j].apos : deps[j].aneg;
                    prog_fap[nprog] = deps[j].fap;
                    prog_neg[nprog] = (a < 0) != (t < 0);
                    prog_mag[nprog++] = labs(a);
                }
        }
    prog_first[2 * NUM_INST] = nprog;
    /* the couplings per PEP instance: a sided pair couples on both sides; sorted by secondary
     * instance (stable), so that pep.c sums one secondary's rows in one run */
    for (j = 0; j < ncpl; j++)
        for (s = 0; s < (cpl_pri[j] < NUM_SIDED ? 2 : 1); s++) {
            int k = ncterm++;
            int sec = cpl_sec[j] + (s ? NUM_PEPS : 0);
            while (k > 0 && cterm_sec[k - 1] > sec) {
                cterm_sec[k] = cterm_sec[k - 1];
                cterm_pri[k] = cterm_pri[k - 1];
                cterm_coef[k] = cterm_coef[k - 1];
                k--;
            }
            cterm_sec[k] = sec;
            cterm_pri[k] = cpl_pri[j] + (s ? NUM_PEPS : 0);
            cterm_coef[k] = cpl_coef[j];
        }
    if (nprog > 255)
        die("too many pep_to_fap terms (%d) for 8-bit offsets", nprog);
}

static void pep_fast_analyse(void)
{
    long hi[NUM_FAPS + 1] = {0}, lo[NUM_FAPS + 1] = {0};
    int i, j, s, n;
    /* The couplings sorted by secondary (stable), so that src/pep.c sums the rows of one
     * secondary in one run; the result does not depend on the order (sum, then clamp once). */
    for (i = 1; i < ncpl; i++)
        for (j = i; j > 0 && cpl_sec[j - 1] > cpl_sec[j]; j--) {
            int t = cpl_sec[j]; long tc = cpl_coef[j];
            cpl_sec[j] = cpl_sec[j - 1]; cpl_sec[j - 1] = t;
            t = cpl_pri[j]; cpl_pri[j] = cpl_pri[j - 1]; cpl_pri[j - 1] = t;
            cpl_coef[j] = cpl_coef[j - 1]; cpl_coef[j - 1] = tc;
        }
    for (i = 0; i < NUM_INST; i++) {
        long term[NUM_FAPS + 1][2];
        memset(term, 0, sizeof term);
        for (s = 0; s < 2; s++) { /* s = 0: P = +1, s = 1: P = -1 */
            long key = q14_mul_ref(16384, s ? key_minus[i] : key_plus[i]);
            term[key_fap[i]][s] += key;
            for (j = 0; j < ndeps; j++)
                if (deps[j].inst == i)
                    term[deps[j].fap][s] += q14_mul_ref(key >= 0 ? deps[j].apos : deps[j].aneg, key);
        }
        pep_sets_fap[key_fap[i]] = 1;
        for (j = 0; j < ndeps; j++)
            if (deps[j].inst == i)
                pep_sets_fap[deps[j].fap] = 1;
        for (n = 1; n <= NUM_FAPS; n++) {
            long a = term[n][0], b = term[n][1];
            hi[n] += a > b ? (a > 0 ? a : 0) : (b > 0 ? b : 0);
            lo[n] += a < b ? (a < 0 ? a : 0) : (b < 0 ? b : 0);
        }
    }
    for (n = 3; n <= NUM_FAPS; n++) {
        long span = fap_intra[n] * fap_qp[n];
        if (pep_sets_fap[n] && (hi[n] > span || lo[n] < (fap_unidir[n] ? 0 : -span)))
            pep_sat_fap[npep_sat++] = n;
    }
}

static void write_pep_fast_h(FILE *f)
{
    fputs("/* pep_to_fap() (src/pep.c): the mask of the FAPs it sets, and the FAPs whose sum can\n"
          " * leave their saturation range (bounded from the tables by the generator); 0 ends the list */\n"
          "extern const uint8_t pepfap_tab_pep_mask[9];\n"
          "/* Its terms per PEP instance i and sign case s (0: P > 0, 1: P < 0): entries\n"
          " * pep_prog_first[2i+s] .. pep_prog_first[2i+s+1]-1, the key first, then the non-key FAPs.\n"
          " * at: bits 0..13 the byte offset of the FAP's value in pepfap_fap_frame_t.value (4 * (FAP\n"
          " * number - 1): no index scaling at run time), bit 15 set for a negative term, bit 14 bit 16\n"
          " * of mag; mag: |extreme| (the key) or |alpha| (Q14, the alpha the key's sign selects). */\n"
          "#define PEPFAP_TERM_AT_MASK 0x3FFFu\n#define PEPFAP_TERM_NEG 0x8000u\n#define PEPFAP_TERM_MAG_BIT16 0x4000u\n"
          "typedef struct {\n    uint16_t at;\n    uint16_t mag;\n} pepfap_pep_term_t;\n", f);
    fprintf(f, "#define PEPFAP_TAB_NUM_SAT %d\n"
               "extern const uint8_t pepfap_tab_sat_fap[PEPFAP_TAB_NUM_SAT + 1];\n", npep_sat);
    fprintf(f, "#define PEPFAP_TAB_NUM_PEP_TERMS %d\n"
               "extern const uint8_t pepfap_tab_pep_prog_first[2 * PEPFAP_TAB_NUM_INST + 1];\n"
               "extern const pepfap_pep_term_t pepfap_tab_pep_prog[PEPFAP_TAB_NUM_PEP_TERMS];\n", nprog);
    fprintf(f, "/* The couplings per PEP instance (both sides of a sided pair), sorted by secondary */\n"
               "#define PEPFAP_TAB_NUM_COUPLE_TERMS %d\n"
               "extern const uint8_t pepfap_tab_couple_term_sec[PEPFAP_TAB_NUM_COUPLE_TERMS];\n"
               "extern const uint8_t pepfap_tab_couple_term_pri[PEPFAP_TAB_NUM_COUPLE_TERMS];\n"
               "extern const int16_t pepfap_tab_couple_term_coef[PEPFAP_TAB_NUM_COUPLE_TERMS];\n\n", ncterm);
}

static void write_pep_fast_c(FILE *f)
{
    long v[NUM_FAPS + 1];
    int n;
    fputs("/* pep_to_fap() fast path: derived from pep_keys.csv, pep_alphas.csv, fap_table.csv */\n", f);
    for (n = 0; n < 9; n++)
        v[n] = 0;
    for (n = 1; n <= NUM_FAPS; n++)
        if (pep_sets_fap[n])
            v[(n - 1) >> 3] |= 1L << ((n - 1) & 7);
    list_u(f, "uint8_t", "pepfap_tab_pep_mask", v, 9, 0);
    for (n = 0; n < npep_sat; n++)
        v[n] = pep_sat_fap[n];
    v[npep_sat] = 0;
    list_u(f, "uint8_t", "pepfap_tab_sat_fap", v, npep_sat + 1, 0);
    for (n = 0; n <= 2 * NUM_INST; n++)
        v[n] = prog_first[n];
    list_u(f, "uint8_t", "pepfap_tab_pep_prog_first", v, 2 * NUM_INST + 1, 0);
    fputs("const pepfap_pep_term_t pepfap_tab_pep_prog[PEPFAP_TAB_NUM_PEP_TERMS] PEPFAP_FLASH = {", f);
    for (n = 0; n < nprog; n++)
        fprintf(f, "%s{0x%04lx, %ld}", n == 0 ? "\n    " : (n % 4 ? ", " : ",\n    "),
                4L * (prog_fap[n] - 1) | (prog_neg[n] ? 0x8000L : 0) | (prog_mag[n] >> 16 ? 0x4000L : 0),
                prog_mag[n] & 0xFFFF);
    fputs("\n};\n\n", f);
    for (n = 0; n < ncterm; n++)
        v[n] = cterm_sec[n];
    list_u(f, "uint8_t", "pepfap_tab_couple_term_sec", v, ncterm, 0);
    for (n = 0; n < ncterm; n++)
        v[n] = cterm_pri[n];
    list_u(f, "uint8_t", "pepfap_tab_couple_term_pri", v, ncterm, 0);
    list_u(f, "int16_t", "pepfap_tab_couple_term_coef", cterm_coef, ncterm, 0);
}

/* ---- firmware link encoder (src/fba_link_enc.c, include/pepfap_fba_link.h) -----------------
 * Everything the link encoder would otherwise derive per frame or per configuration, for each
 * fap_quant it supports (a power of two: every step qp * fap_quant of a PEP-driven FAP is then a
 * power of two, qp being 1, 2, 4 or 128 for them; checked here) and each range choice:
 * built-in ranges (SPEC.md 4.1: code ceil(intra_range / 60), the same code for max and min) or
 * ranges fitted to pep_to_fap() (the codes pepfap_fba_pep_ranges() gives, SPEC.md "Firmware
 * ranges"). Per PEP-driven FAP, in ascending order: min = -(code_min * 60 / s) levels (C
 * truncation, s = fap_quant), n = max - min + 1 symbols, shift = log2 step, and the arithmetic
 * coder's constants for a uniform model of n symbols (fba_uniform_prepare(): nsh = n | clz16(n)
 * << 12, inv = floor((2^32 - 1) / (n << clz16(n))) - 2^16), computed here with 64-bit host
 * arithmetic. tests/test_fba_link.c compares them with the library's own derivation. */
#define LINK_NQ 4
static const int link_q[LINK_NQ] = {1, 2, 4, 8};

static long link_levels(long v, int q)
{
    return q <= 1 ? v * 60 : (v * 60) / q;
}

static long link_fit_code(long x, int f, int q)
{
    long step = fap_qp[f] * q, mag = labs(x), level = (mag + step - 1) / step, v;
    for (v = 0; v <= 31; v++)
        if (link_levels(v, q) >= level)
            return v;
    die("FAP %d: fitted range beyond code 31 at fap_quant %d", f, q);
    return 31;
}

static int link_log2(long x, int f)
{
    int k = 0;
    while ((1L << k) < x)
        k++;
    if ((1L << k) != x)
        die("FAP %d: step %ld is not a power of two (the link encoder needs one)", f, x);
    return k;
}

static int link_nfaps(void)
{
    int n, c = 0;
    for (n = 3; n <= NUM_FAPS; n++)
        c += pep_sets_fap[n];
    return c;
}

static void write_link_h(FILE *f)
{
    int i;
    fprintf(f, "/* Firmware link encoder (src/fba_link_enc.c): the PEP-driven low-level FAPs (array index,\n"
               " * ascending) and one profile per fap_quant and range choice (tables/gen_tables.c) */\n"
               "#define PEPFAP_TAB_LINK_FAPS %d\n"
               "extern const uint8_t pepfap_tab_link_index[PEPFAP_TAB_LINK_FAPS];\n"
               "typedef struct {\n"
               "    int16_t min;   /* intra range minimum, levels */\n"
               "    uint16_t nsh;  /* symbols n (bits 0..11), clz16(n) (bits 12..15) */\n"
               "    uint16_t inv;  /* floor((2^32 - 1) / (n << clz16(n))) - 2^16 */\n"
               "    uint8_t shift; /* log2 of the step qp * fap_quant */\n"
               "    uint8_t vmax;  /* range codes sent in the tables */\n"
               "    uint8_t vmin;\n"
               "} pepfap_link_fap_t;\n"
               "struct pepfap_fba_link_profile {\n"
               "    uint8_t fap_quant;\n"
               "    uint8_t fitted; /* 1: the ranges go out as range tables */\n"
               "    pepfap_link_fap_t fap[PEPFAP_TAB_LINK_FAPS];\n"
               "};\n",
            link_nfaps());
    for (i = 0; i < LINK_NQ; i++)
        fprintf(f, "extern const struct pepfap_fba_link_profile pepfap_fba_link_q%d;\n"
                   "extern const struct pepfap_fba_link_profile pepfap_fba_link_q%d_fitted;\n",
                link_q[i], link_q[i]);
    fputs("\n", f);
}

static void write_link_c(FILE *f)
{
    long v[NUM_FAPS];
    int n, c = 0, i, fitted;
    fputs("/* firmware link encoder: PEP-driven FAPs (pep_to_fap()), profiles (write_link_h()) */\n", f);
    for (n = 3; n <= NUM_FAPS; n++)
        if (pep_sets_fap[n])
            v[c++] = n - 1;
    list_u(f, "uint8_t", "pepfap_tab_link_index", v, c, 0);
    for (i = 0; i < LINK_NQ; i++)
        for (fitted = 0; fitted < 2; fitted++) {
            int q = link_q[i], k = 0;
            fprintf(f, "const struct pepfap_fba_link_profile pepfap_fba_link_q%d%s PEPFAP_FLASH = {%d, %d, {",
                    q, fitted ? "_fitted" : "", q, fitted);
            for (n = 3; n <= NUM_FAPS; n++) {
                long vmax, vmin, max, min, nsym, d;
                int clz = 0;
                unsigned long long inv;
                if (!pep_sets_fap[n])
                    continue;
                if (fitted) {
                    vmax = link_fit_code(fit_max[n], n, q);
                    vmin = link_fit_code(fit_min[n], n, q);
                } else { /* fba_default_range_v(): ceil(intra / 60), at most 31 */
                    vmax = vmin = fap_intra[n] > 1860 ? 31 : (fap_intra[n] + 59) / 60;
                }
                max = link_levels(vmax, q);
                min = -link_levels(vmin, q);
                nsym = max - min + 1;
                if (nsym < 1 || nsym > 4095)
                    die("FAP %d: %ld symbols", n, nsym);
                while (((nsym << clz) & 0x8000L) == 0)
                    clz++;
                d = nsym << clz;
                inv = 0xFFFFFFFFull / (unsigned long long)d - 0x10000ull;
                fprintf(f, "%s{%ld, 0x%04lx, 0x%04llx, %d, %ld, %ld}", k == 0 ? "\n    " : (k % 3 ? ", " : ",\n    "),
                        min, nsym | (long)clz << 12, inv, link_log2(fap_qp[n] * q, n), vmax, vmin);
                k++;
            }
            fputs("\n}};\n\n", f);
        }
}

static void write_h(const char *dir)
{
    FILE *f = create(dir, "pepfap_tables.h");
    int i;
    fputs(banner, f);
    fputs("/* Internal: the library's const tables (in flash, PEPFAP_FLASH). */\n"
          "#ifndef PEPFAP_TABLES_H\n#define PEPFAP_TABLES_H\n\n#include <stdint.h>\n\n"
          "/* Flash placement and reads (PEPFAP_FLASH, PEPFAP_RD_*, pepfap_rd_i16/i32): the\n"
          " * hand-written port header; this file holds data only. */\n"
          "#include \"pepfap_port.h\"\n\n",
          f);
    fprintf(f, "#define PEPFAP_TAB_NUM_INST %d /* PEP instances: id (left/single), %d + id (right) */\n",
            NUM_INST, NUM_PEPS);
    fprintf(f, "#define PEPFAP_TAB_NUM_DEPS %d\n#define PEPFAP_TAB_NUM_COUPLINGS %d\n\n", ndeps, ncpl);
    fputs("/* FAP table, index = FAP number - 1 */\n"
          "extern const uint8_t pepfap_tab_fap_group[68];\n"
          "extern const uint8_t pepfap_tab_fap_unit[68];\n"
          "extern const uint8_t pepfap_tab_fap_unidir[68];\n"
          "extern const uint16_t pepfap_tab_fap_qp[68];\n"
          "extern const uint16_t pepfap_tab_fap_intra[68];\n"
          "extern const uint16_t pepfap_tab_fap_inter[68];\n\n"
          "/* Key FAP and signed extremes per PEP instance (FAP units) */\n"
          "extern const uint8_t pepfap_tab_key_fap[PEPFAP_TAB_NUM_INST];\n"
          "extern const int32_t pepfap_tab_key_plus[PEPFAP_TAB_NUM_INST];\n"
          "extern const int32_t pepfap_tab_key_minus[PEPFAP_TAB_NUM_INST];\n"
          "/* Non-key FAPs of instance i: entries dep_first[i] .. dep_first[i+1]-1; alphas in Q14 */\n"
          "extern const uint8_t pepfap_tab_dep_first[PEPFAP_TAB_NUM_INST + 1];\n"
          "extern const uint8_t pepfap_tab_dep_fap[PEPFAP_TAB_NUM_DEPS];\n"
          "extern const int16_t pepfap_tab_dep_alpha_pos[PEPFAP_TAB_NUM_DEPS];\n"
          "extern const int16_t pepfap_tab_dep_alpha_neg[PEPFAP_TAB_NUM_DEPS];\n\n"
          "/* Couplings: signed Q14 coefficient, primary and secondary PEP ids; sorted by secondary */\n"
          "extern const uint8_t pepfap_tab_couple_primary[PEPFAP_TAB_NUM_COUPLINGS];\n"
          "extern const uint8_t pepfap_tab_couple_secondary[PEPFAP_TAB_NUM_COUPLINGS];\n"
          "extern const int16_t pepfap_tab_couple_coef[PEPFAP_TAB_NUM_COUPLINGS];\n\n",
          f);
    write_fit_h(f);
    write_pep_fast_h(f);
    write_link_h(f);
    fprintf(f, "/* Expressions, Q14: rows 0..%d neutral + paper Table 4 (pepfap_expression_id_t), then %d user\n"
               " * preset(s) of tables/expressions.csv */\n"
               "#define PEPFAP_EXPR_TABLE_COUNT %d\n"
               "extern const int16_t pepfap_tab_expr_pep[PEPFAP_EXPR_TABLE_COUNT][12];\n\n",
            NUM_PAPER_EXPR - 1, nexpr - NUM_PAPER_EXPR, nexpr);
    fputs("/* Texts, for the host-name functions only (src/fap_names.c defines\n"
          " * PEPFAP_TABLES_WANT_NAMES); kept out of the numeric object so firmware that never asks\n"
          " * for a name does not carry them. */\n#ifdef PEPFAP_TABLES_WANT_NAMES\n", f);
    fputs("static const char *const pepfap_tab_fap_name[68] = {", f);
    for (i = 1; i <= NUM_FAPS; i++)
        fprintf(f, "%s\"%s\"", i == 1 ? "\n    " : ((i - 1) % 4 ? ", " : ",\n    "), fap_name[i]);
    fputs("\n};\nstatic const char *const pepfap_tab_fap_direction[68] = {", f);
    for (i = 1; i <= NUM_FAPS; i++)
        fprintf(f, "%s\"%s\"", i == 1 ? "\n    " : ((i - 1) % 6 ? ", " : ",\n    "), fap_dir[i]);
    fputs("\n};\nstatic const char *const pepfap_tab_unit_name[7] = {", f);
    for (i = 0; i < 7; i++)
        fprintf(f, "%s\"%s\"", i ? ", " : "", unit_names[i]);
    fputs("};\nstatic const char *const pepfap_tab_pep_label[12] = {", f);
    for (i = 0; i < NUM_PEPS; i++)
        fprintf(f, "%s\"%s\"", i ? ", " : "", pep_labels[i]);
    fputs("};\nstatic const char *const pepfap_tab_pep_meaning[12] = {", f);
    for (i = 0; i < NUM_PEPS; i++)
        fprintf(f, "\n    \"%s (+) / %s (-)\",", pep_pos[i], pep_neg[i]);
    fputs("\n};\nstatic const char *const pepfap_tab_expr_name[PEPFAP_EXPR_TABLE_COUNT] = {", f);
    for (i = 0; i < nexpr; i++)
        fprintf(f, "%s\"%s\"", i ? ", " : "", expr_name[i]);
    fputs("};\n#endif /* PEPFAP_TABLES_WANT_NAMES */\n\n#endif /* PEPFAP_TABLES_H */\n", f);
    close_out(f);
}

/* Public: the compiled-in expression names for firmware that looks names up itself and keeps
 * them in flash as one string (a pointer table of string literals would sit in AVR RAM):
 * "name\0" per row, the literal's own NUL as an empty last name. A macro, so it costs nothing
 * where it is not used. Names start with a letter, so no "\0" is read together with a following
 * digit as a longer octal escape. */
static void write_names_h(const char *dir)
{
    FILE *f = create(dir, "pepfap_expression_names.h");
    int i;
    fputs(banner, f);
    fputs("/* The compiled-in expressions by name (tables/expressions.csv): the paper's 8, then the user\n"
          " * presets, in pepfap_expression_id_t order. */\n"
          "#ifndef PEPFAP_EXPRESSION_NAMES_H\n#define PEPFAP_EXPRESSION_NAMES_H\n\n",
          f);
    fputs("/* The names as one string: each ended by '\\0', the list by an empty name (for firmware\n"
          " * that searches them in flash, examples/serial_demo/script.c) */\n"
          "#define PEPFAP_EXPRESSION_NAMES_PACKED",
          f);
    for (i = 0; i < nexpr; i++)
        fprintf(f, "%s\"%s\\0\"", i % 6 ? " " : " \\\n    ", expr_name[i]);
    fputs("\n\n#endif /* PEPFAP_EXPRESSION_NAMES_H */\n", f);
    close_out(f);
}

static void write_c(const char *dir)
{
    FILE *f = create(dir, "pepfap_tables.c");
    long v[NUM_FAPS + 1 > MAX_DEPS ? NUM_FAPS + 1 : MAX_DEPS];
    long first[NUM_INST + 1];
    int order[MAX_DEPS];
    int i, j, k;

    fputs(banner, f);
    fputs("#include \"pepfap_tables.h\"\n\n", f);
    fputs("/* tables/fap_table.csv */\n", f);
#define FAPCOL(arr, type, name)                                                                    \
    do {                                                                                           \
        for (i = 1; i <= NUM_FAPS; i++)                                                            \
            v[i - 1] = (long)(arr)[i];                                                             \
        list_u(f, type, name, v, NUM_FAPS, 0);                                                     \
    } while (0)
    FAPCOL(fap_group, "uint8_t", "pepfap_tab_fap_group");
    FAPCOL(fap_unit, "uint8_t", "pepfap_tab_fap_unit");
    FAPCOL(fap_unidir, "uint8_t", "pepfap_tab_fap_unidir");
    FAPCOL(fap_qp, "uint16_t", "pepfap_tab_fap_qp");
    FAPCOL(fap_intra, "uint16_t", "pepfap_tab_fap_intra");
    FAPCOL(fap_inter, "uint16_t", "pepfap_tab_fap_inter");

    fputs("/* tables/pep_keys.csv */\n", f);
    for (i = 0; i < NUM_INST; i++)
        v[i] = key_fap[i];
    list_u(f, "uint8_t", "pepfap_tab_key_fap", v, NUM_INST, 0);
    list_u(f, "int32_t", "pepfap_tab_key_plus", key_plus, NUM_INST, 0);
    list_u(f, "int32_t", "pepfap_tab_key_minus", key_minus, NUM_INST, 0);

    /* dependents sorted by instance index (stable: CSV order inside an instance) */
    k = 0;
    for (i = 0; i < NUM_INST; i++) {
        first[i] = k;
        for (j = 0; j < ndeps; j++)
            if (deps[j].inst == i)
                order[k++] = j;
    }
    first[NUM_INST] = k;
    fputs("/* tables/pep_alphas.csv */\n", f);
    list_u(f, "uint8_t", "pepfap_tab_dep_first", first, NUM_INST + 1, 0);
    for (i = 0; i < ndeps; i++)
        v[i] = deps[order[i]].fap;
    list_u(f, "uint8_t", "pepfap_tab_dep_fap", v, ndeps, 0);
    for (i = 0; i < ndeps; i++)
        v[i] = deps[order[i]].apos;
    list_u(f, "int16_t", "pepfap_tab_dep_alpha_pos", v, ndeps, 0);
    for (i = 0; i < ndeps; i++)
        v[i] = deps[order[i]].aneg;
    list_u(f, "int16_t", "pepfap_tab_dep_alpha_neg", v, ndeps, 0);

    fputs("/* tables/coupling.csv */\n", f);
    for (i = 0; i < ncpl; i++)
        v[i] = cpl_pri[i];
    list_u(f, "uint8_t", "pepfap_tab_couple_primary", v, ncpl, 0);
    for (i = 0; i < ncpl; i++)
        v[i] = cpl_sec[i];
    list_u(f, "uint8_t", "pepfap_tab_couple_secondary", v, ncpl, 0);
    list_u(f, "int16_t", "pepfap_tab_couple_coef", cpl_coef, ncpl, 0);
    write_pep_fast_c(f);

    fputs("/* tables/expressions.csv */\n"
          "const int16_t pepfap_tab_expr_pep[PEPFAP_EXPR_TABLE_COUNT][12] PEPFAP_FLASH = {\n", f);
    for (i = 0; i < nexpr; i++) {
        fputs("    {", f);
        for (k = 0; k < NUM_PEPS; k++)
            fprintf(f, "%s%ld", k ? ", " : "", expr_pep[i][k]);
        fprintf(f, "}, /* %s */\n", expr_name[i]);
    }
    fputs("};\n", f);
    write_fit_c(f);
    write_link_c(f);
    close_out(f);
}

int main(int argc, char **argv)
{
    if (argc != 3 && argc != 4) {
        fprintf(stderr, "usage: gen_tables TABLE_DIR OUT_DIR [PUBLIC_INCLUDE_DIR]\n");
        return 2;
    }
    read_fap_table(argv[1]);
    read_peps(argv[1]);
    read_keys(argv[1]);
    read_alphas(argv[1]);
    read_coupling(argv[1]);
    read_expressions(argv[1]);
    compute_fit();
    pep_fast_analyse();
    pep_prog_build();
    write_h(argv[2]);
    write_c(argv[2]);
    write_names_h(argc == 4 ? argv[3] : argv[2]); /* public: pepfap_expression_names.h */
    return 0;
}
