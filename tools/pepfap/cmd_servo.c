/* SPDX-License-Identifier: Zlib */
/* pepfap servo: FAP frames (an .fba stream or an ASCII .fap file) to servo pulse widths per frame
 * through the library's servo mapper (limits, slew, relax), as CSV text, or as the PCA9685 I2C
 * register writes a firmware would send. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmds.h"
#include "fapfile.h"
#include "fbaio.h"
#include "outfile.h"
#include "pepfap.h"
#include "servo_calibrate.h"

typedef struct {
    pepfap_servo_channel_t ch[PEPFAP_SERVO_MAX_CHANNELS];
    char names[PEPFAP_SERVO_MAX_CHANNELS][32];
    pepfap_servo_map_t map;
} map_file_t;

static void usage(FILE *out)
{
    fputs("usage: pepfap servo IN.fba|IN.fap|- [--map FILE] [--pca9685] [--relax] [-o OUT]\n"
          "       pepfap servo --print-map [--map FILE]\n"
          "       pepfap servo --calibrate DEVICE [--baud B]   (interactive, see --calibrate --help)\n"
          "Runs every frame through the servo mapper (built-in: the 9-servo hobby face) and\n"
          "prints the pulse widths in microseconds per frame as CSV (0 = outputs off).\n"
          "  --pca9685    print the PCA9685 I2C writes instead (register byte first, hex)\n"
          "  --map FILE   a servo map in the text format printed by --print-map\n"
          "  --relax      after the input, frame periods without frames until the outputs are\n"
          "               off (what a receiver does when its sender stops)\n"
          "A frame the decoder drops counts as a frame period without a valid frame.\n",
          out);
}

static int usage_error(const char *msg, const char *arg)
{
    return usage_msg("pepfap servo", msg, arg);
}

/* ---- map files -------------------------------------------------------------------------------
 *   # comment
 *   relax_after FRAMES
 *   relax_slew US
 *   NAME NEUTRAL MIN MAX DIR US PER_UNITS SLEW FAP:WEIGHT [FAP:WEIGHT [FAP:WEIGHT]]
 * gain = US microseconds per PER_UNITS FAP units; DIR is +1 or -1; WEIGHT in [-1, 1]. */
static void print_map(FILE *out, const pepfap_servo_map_t *map)
{
    unsigned c, t;
    fprintf(out, "# pepfap servo map: NAME NEUTRAL MIN MAX DIR US PER_UNITS SLEW FAP:WEIGHT...\n"
                 "# gain = US microseconds per PER_UNITS FAP units (here PER_UNITS = 65536, US = gain_q16)\n");
    fprintf(out, "relax_after %u\nrelax_slew %u\n", (unsigned)map->relax_after, (unsigned)map->relax_slew_us);
    for (c = 0; c < map->count; c++) {
        const pepfap_servo_channel_t *ch = &map->channel[c];
        fprintf(out, "%s %u %u %u %+d %lu 65536 %u", ch->name ? ch->name : "servo", (unsigned)ch->neutral_us,
                (unsigned)ch->min_us, (unsigned)ch->max_us, (int)ch->direction,
                (unsigned long)ch->gain_q16, (unsigned)ch->slew_us);
        for (t = 0; t < PEPFAP_SERVO_MAX_TERMS && ch->term[t].fap; t++)
            fprintf(out, " %u:%.6g", (unsigned)ch->term[t].fap, ch->term[t].weight / 16384.0);
        fputc('\n', out);
    }
}

static int load_map(const char *path, map_file_t *m)
{
    FILE *f = fopen(path, "r");
    char line[512];
    unsigned lineno = 0, n = 0;
    memset(m, 0, sizeof *m);
    m->map.relax_after = 25;
    m->map.relax_slew_us = 10;
    if (!f) {
        fprintf(stderr, "pepfap servo: cannot open %s: %s\n", path, strerror(errno));
        return -1;
    }
    while (fgets(line, sizeof line, f)) {
        char name[32], *p = line, *hash = strchr(line, '#');
        unsigned neutral, lo, hi, slew, fap, v;
        int dir, used, t = 0;
        double us, per, w;
        lineno++;
        if (hash)
            *hash = '\0';
        if (sscanf(p, " %31s%n", name, &used) != 1)
            continue;
        if (strcmp(name, "relax_after") == 0 || strcmp(name, "relax_slew") == 0) {
            if (sscanf(p + used, "%u", &v) != 1 || v < 1 || v > 65535)
                goto bad;
            if (name[6] == 'a')
                m->map.relax_after = (uint16_t)v;
            else
                m->map.relax_slew_us = (uint16_t)v;
            continue;
        }
        if (n == PEPFAP_SERVO_MAX_CHANNELS)
            goto bad;
        p += used;
        if (sscanf(p, "%u %u %u %d %lf %lf %u%n", &neutral, &lo, &hi, &dir, &us, &per, &slew, &used) != 7 ||
            neutral > 65535 || lo > 65535 || hi > 65535 || slew > 65535 || !(per > 0) || us < 0 ||
            us / per * 65536.0 > 16777216.0)
            goto bad;
        p += used;
        memcpy(m->names[n], name, sizeof m->names[n]);
        m->ch[n].name = m->names[n];
        m->ch[n].neutral_us = (uint16_t)neutral;
        m->ch[n].min_us = (uint16_t)lo;
        m->ch[n].max_us = (uint16_t)hi;
        m->ch[n].direction = (int8_t)(dir < 0 ? -1 : (dir > 0 ? 1 : 0));
        m->ch[n].gain_q16 = (uint32_t)(us / per * 65536.0 + 0.5);
        m->ch[n].slew_us = (uint16_t)slew;
        while (sscanf(p, " %u:%lf%n", &fap, &w, &used) == 2) {
            if (t == PEPFAP_SERVO_MAX_TERMS || fap > 255 || w < -1 || w > 1)
                goto bad;
            m->ch[n].term[t].fap = (uint8_t)fap;
            m->ch[n].term[t].weight = (pepfap_q14_t)(w * 16384.0 + (w < 0 ? -0.5 : 0.5));
            t++;
            p += used;
        }
        if (sscanf(p, " %1s", name) == 1 || t == 0)
            goto bad;
        n++;
    }
    fclose(f);
    m->map.channel = m->ch;
    m->map.count = (uint8_t)n;
    return 0;
bad:
    fprintf(stderr, "pepfap servo: %s:%u: bad line (see pepfap servo --print-map)\n", path, lineno);
    fclose(f);
    return -1;
}

/* ---- output ------------------------------------------------------------------------------------ */
typedef struct {
    FILE *out;
    int pca;
    unsigned long frame;
} sink_t;

static void emit(sink_t *s, pepfap_servo_t *servo, const pepfap_fap_frame_t *frame)
{
    static const char *const states[] = {"off", "active", "relaxing"};
    unsigned c;
    pepfap_err_t r = pepfap_servo_update(servo, frame);
    if (r < 0)
        return;
    if (s->pca) {
        uint8_t buf[1 + 4 * PEPFAP_SERVO_MAX_CHANNELS];
        size_t n = pepfap_pca9685_frame_write(servo, buf, sizeof buf), i;
        fprintf(s->out, "frame %lu", s->frame);
        for (i = 0; i < n; i++)
            fprintf(s->out, " %02X", (unsigned)buf[i]);
        fputc('\n', s->out);
    } else {
        fprintf(s->out, "%lu,%s", s->frame, states[servo->state < 3 ? servo->state : 0]);
        for (c = 0; c < servo->map->count; c++)
            fprintf(s->out, ",%u", (unsigned)pepfap_servo_pulse(servo, c));
        fputc('\n', s->out);
    }
    s->frame++;
}

static void header(sink_t *s, const pepfap_servo_map_t *map)
{
    unsigned c;
    if (s->pca) {
        uint8_t buf[2];
        unsigned i;
        fprintf(s->out, "# PCA9685 at I2C address 0x%02X, 50 Hz: one write per line, register first\n",
                PEPFAP_PCA9685_ADDR);
        for (i = 0; i < PEPFAP_PCA9685_INIT_WRITES; i++)
            if (pepfap_pca9685_init_write(i, buf, sizeof buf) == 2)
                fprintf(s->out, "init %02X %02X%s\n", (unsigned)buf[0], (unsigned)buf[1],
                        i == 3 ? "  # then wait 500 us" : "");
        return;
    }
    fputs("frame,state", s->out);
    for (c = 0; c < map->count; c++)
        fprintf(s->out, ",%s", map->channel[c].name ? map->channel[c].name : "servo");
    fputc('\n', s->out);
}

/* Decoding an .fba held in memory: every frame (or NULL for a dropped frame) goes to emit()
 * when sink is not NULL. */
typedef struct {
    sink_t *sink;
    pepfap_servo_t *servo;
    long frames;
} fba_run_t;

static int fba_event(void *ctx, pepfap_err_t r, const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info)
{
    fba_run_t *run = ctx;
    (void)info;
    if (r == PEPFAP_FRAME)
        run->frames++;
    if (run->sink && (r == PEPFAP_FRAME || r < 0))
        emit(run->sink, run->servo, f);
    return 0;
}

/* Returns the number of frames decoded, or -1 if the decoder could not start. */
static long run_fba(const unsigned char *data, size_t len, int integrity, sink_t *s, pepfap_servo_t *servo)
{
    static fbaio_t io;
    fba_run_t run;
    run.sink = s;
    run.servo = servo;
    run.frames = 0;
    if (fbaio_init(&io, integrity ? PEPFAP_FBADEC_INTEGRITY : 0u, 0) != 0)
        return -1;
    (void)fbaio_run_mem(&io, data, len, fba_event, &run);
    fbaio_free(&io);
    return run.frames;
}

typedef struct {
    const char *in_path, *out_path, *map_path;
    int pca, print, relax;
} servo_opts_t;

/* The options; -1 to go on, else the exit status. */
static int servo_parse(int argc, char **argv, servo_opts_t *o)
{
    int i;
    memset(o, 0, sizeof *o);
    o->out_path = "-";
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--pca9685") == 0)
            o->pca = 1;
        else if (strcmp(a, "--relax") == 0)
            o->relax = 1;
        else if (strcmp(a, "--print-map") == 0)
            o->print = 1;
        else if (strcmp(a, "--map") == 0 || strcmp(a, "-o") == 0) {
            if (i + 1 >= argc)
                return usage_error(a[1] == 'o' ? "-o needs a file" : "--map needs a file", NULL);
            if (a[1] == 'o')
                o->out_path = argv[++i];
            else
                o->map_path = argv[++i];
        } else if (a[0] == '-' && a[1] != '\0')
            return usage_error("unknown option", a);
        else if (o->in_path)
            return usage_error("more than one input", a);
        else
            o->in_path = a;
    }
    return -1;
}

/* The input's frames through the mapper into sink. 0, or 1 after a message. */
static int servo_frames(const servo_opts_t *o, const unsigned char *data, size_t len, sink_t *sink,
                        pepfap_servo_t *servo)
{
    long frames = 0;
    /* An FBA stream begins with a start code (a 0x00 byte); a .fap file with its version text. */
    if (data[0] != 0) {
        fapfile_read_opts_t ro;
        fapfile_t ff;
        FILE *mem = fmemopen((void *)(uintptr_t)data, len, "r");
        size_t k;
        int bad;
        fapfile_read_opts_default(&ro);
        ro.diag = stderr;
        ro.name = o->in_path;
        ro.clamp = 1;
        bad = !mem || fapfile_read(mem, &ro, &ff) != 0;
        if (mem)
            fclose(mem);
        if (bad)
            return 1;
        for (k = 0; k < ff.count; k++)
            emit(sink, servo, &ff.frames[k]);
        frames = (long)ff.count;
        fapfile_free(&ff);
    } else {
        /* Live links carry the integrity field, files usually not: take the reading that
         * decodes frames. */
        int integrity = run_fba(data, len, 1, NULL, NULL) > 0;
        if ((frames = run_fba(data, len, integrity, sink, servo)) < 0) {
            fprintf(stderr, "pepfap servo: cannot start the decoder\n");
            return 1;
        }
    }
    if (frames == 0) { /* as decode, info and render: no frame is a failure */
        fprintf(stderr, "pepfap servo: %s: no frame could be decoded\n", o->in_path);
        return 1;
    }
    return 0;
}

/* Input to OUT, by the output rule (outfile.h): written to a temporary file, renamed over OUT
 * only when the whole input went through; a bad input found on the way leaves OUT as it was. */
static int servo_run(const servo_opts_t *o, const pepfap_servo_map_t *map, pepfap_servo_t *servo)
{
    sink_t sink;
    outfile_t of;
    unsigned char *data;
    size_t len = 0;
    int rc;
    if (!(data = fbaio_read_all("pepfap servo", o->in_path, stderr, &len)))
        return 1;
    if (len == 0) {
        fprintf(stderr, "pepfap servo: %s: empty input\n", fbaio_name(o->in_path));
        free(data);
        return 1;
    }
    if (outfile_open(&of, "pepfap servo", o->out_path, &o->in_path, 1) != 0) {
        free(data);
        return 1;
    }
    sink.out = of.fp;
    sink.pca = o->pca;
    sink.frame = 0;
    header(&sink, map);
    rc = servo_frames(o, data, len, &sink, servo);
    free(data);
    /* The relax state ends OFF after relax_after - 1 holds, at most 3000 / relax_slew_us easing
     * periods and one at neutral: 65535 periods are more than enough, the bound is a guard. */
    if (o->relax && rc == 0 && servo->state != PEPFAP_SERVO_OFF) {
        unsigned long k;
        for (k = 0; k < 65535ul + 3000ul + 2ul && servo->state != PEPFAP_SERVO_OFF; k++)
            emit(&sink, servo, NULL);
    }
    if (rc != 0) {
        outfile_abort(&of);
        return rc;
    }
    if (ferror(of.fp)) {
        outfile_fail(&of, errno);
        return 1;
    }
    return outfile_commit(&of) == 0 ? 0 : 1;
}

int cmd_servo(int argc, char **argv)
{
    servo_opts_t o;
    map_file_t mf;
    const pepfap_servo_map_t *map = &pepfap_servo_hobby_face;
    pepfap_servo_t servo;
    int i, r;

    for (i = 1; i < argc; i++)
        if (strcmp(argv[i], "--calibrate") == 0)
            return servo_calibrate(argc, argv);
    if ((r = servo_parse(argc, argv, &o)) >= 0)
        return r;
    if (o.map_path) {
        if (load_map(o.map_path, &mf) != 0)
            return 1;
        map = &mf.map;
    }
    if (pepfap_servo_init(&servo, map) != PEPFAP_OK) {
        fprintf(stderr, "pepfap servo: %s: the map breaks a rule of pepfap_servo.h (limits, direction, "
                        "FAP 3..68, 1..16 channels)\n", o.map_path ? o.map_path : "built-in map");
        return 1;
    }
    if (o.print) {
        print_map(stdout, map);
        return 0;
    }
    if (!o.in_path)
        return usage_error("missing input (IN.fba, IN.fap or -)", NULL);
    if (outfile_is_input(o.out_path, &o.in_path, 1)) {
        fprintf(stderr, "pepfap servo: the output '%s' is the input (refused; nothing was changed)\n", o.out_path);
        return 2;
    }
    return servo_run(&o, map, &servo);
}
