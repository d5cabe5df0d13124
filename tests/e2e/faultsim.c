/* SPDX-License-Identifier: Zlib */
/* faultsim: measures what byte faults on the link do to the frames a receiver passes on.
 *
 * It plays the demo's built-in script (looped to --frames frames) through pep_to_fap() and the
 * encoder as the firmware does (plus a frame counter in FAP 65, so that frames can be told apart), decodes the clean stream once (the frames a receiver
 * must reconstruct), then corrupts a copy of the bytes at set rates (bit flips, dropped,
 * duplicated bytes, cuts) with a seeded PRNG, decodes that and classifies every frame:
 *
 *   passed-bad   a frame the decoder emitted that equals no sent frame (a corrupted value
 *                reached the output: what a servo would act on)
 *   lost-clean   a sent frame whose bytes (and the 3 bytes of look-ahead after it) were not
 *                touched, that follows an untouched intra frame, and still did not arrive
 *   resync       per run of touched frames: the first frame that arrives after it should come no
 *                later than the first untouched intra frame (so within one intra period when
 *                that intra frame is clean); resyncs later than that are counted, and --check
 *                fails on any later than the second untouched intra frame. The worst delay in
 *                frame periods is reported.
 *
 * and runs the hobby-face servo mapper over the received frames (NULL for each missing period):
 * no step may exceed a channel's slew limit and no pulse may leave its limits.
 *
 * --link: the serial demo's default link instead (examples/serial_demo/demo.c): fap_quant 8,
 * intra ranges of pepfap_fba_pep_ranges() sent every 50 frames, symmetric mode (right sides
 * dropped, filled in by the decoder); the watermark then counts in steps of 8 (225 values) and
 * FAP 65 gets a range code of its own.
 *
 *   faultsim [--link] [--inter] [--intra-period N] [--no-integrity] [--frames N] [--seed N] [--runs N]
 *            [--flip P] [--drop P] [--dup P] [--cut P:LEN] [--check | --strict] [--quiet]
 *
 * --check: exit 1 if any frame passed bad, a resync came later than the second clean intra
 * frame after a fault, a value left its range, or the servo check failed. Clean frames lost and
 * resyncs later than the first clean intra frame are reported (see the report in README.md);
 * --strict fails on them too (every resync at the first clean intra frame, no clean frame lost). Without it the figures are only reported. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fbaio.h"
#include "pepfap.h"
#include "same_frame.h"
#include "script.h"

typedef struct {
    double flip, drop, dup, cut;
    unsigned long cut_len;
} faults_t;

static uint64_t rng;
static double rnd(void)
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return (double)((rng * 0x2545F4914F6CDD1Dull) >> 11) / 9007199254740992.0;
}

typedef struct {
    uint8_t *bytes;
    size_t len, cap;
    size_t *frame_end; /* byte offset of the end of frame i */
    uint8_t *is_intra;
    size_t frames;
} stream_t;

static void put(stream_t *s, const uint8_t *b, size_t n)
{
    if (s->len + n > s->cap) {
        s->cap = (s->len + n) * 2;
        s->bytes = realloc(s->bytes, s->cap);
        if (!s->bytes)
            exit(3);
    }
    memcpy(s->bytes + s->len, b, n);
    s->len += n;
}

static int link_mode; /* --link */

/* The firmware's frame loop (demo.c), recording where each frame ends. */
static int encode(const pepfap_fba_config_t *cfg, size_t frames, stream_t *s)
{
    script_player_t sp;
    pepfap_pep_frame_t pep;
    pepfap_fap_frame_t fap;
    pepfap_fba_enc_t enc;
    static uint8_t out[PEPFAP_FBA_END_BYTES_MAX];
    uint16_t *work = NULL;
    size_t len, words = 0;
    pepfap_err_t r;
    if (cfg->profile == PEPFAP_FBA_INTER) {
        words = pepfap_fba_enc_work_words(cfg, NULL);
        work = calloc(words ? words : 1, sizeof *work);
    }
    if (pepfap_fba_enc_init(&enc, cfg, work, words) != PEPFAP_OK)
        return -1;
    s->frame_end = calloc(frames, sizeof *s->frame_end);
    s->is_intra = calloc(frames, 1);
    script_begin(&sp, NULL, cfg->frame_rate);
    while (s->frames < frames) {
        r = script_next(&sp, &pep);
        if (r == PEPFAP_END) {
            script_begin(&sp, NULL, cfg->frame_rate);
            continue;
        }
        if (r < 0 || pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) < 0)
            return -1;
        if (link_mode)
            (void)pepfap_fap_lr_drop_right(&fap);
        /* Watermark: FAP 65 (an ear, unused by the PEPs) counts the frames, so that every sent
         * frame differs from its neighbours and a received frame identifies its sent frame even
         * while the script holds a face. */
        if (link_mode) /* fap_quant 8: whole steps of 8 within FAP 65's +-900: 225 values, code 15 */
            pepfap_fap_set(&fap, 65, ((int32_t)(s->frames % 225u) - 112) * 8);
        else
            pepfap_fap_set(&fap, 65, (int32_t)(s->frames % 1024u) - 512);
        if (pepfap_fba_enc_frame(&enc, &fap, out, sizeof out, &len) < 0)
            return -1;
        put(s, out, len);
        s->is_intra[s->frames] = (enc.last_events & PEPFAP_FBA_EV_INTRA) != 0;
        s->frame_end[s->frames++] = s->len;
    }
    if (pepfap_fba_enc_end(&enc, out, sizeof out, &len) < 0)
        return -1;
    put(s, out, len);
    free(work);
    return 0;
}

typedef struct {
    pepfap_fap_frame_t *f;
    size_t n, cap;
    unsigned long errors, resyncs;
} frames_t;

/* Decodes the bytes as a receiver would, arriving in UART-sized pieces (host/fbaio.h). */
static int decode(const uint8_t *b, size_t len, int integrity, frames_t *out)
{
    static fbaio_t io;
    pepfap_fap_frame_t f;
    size_t off = 0, chunk = getenv("FAULTSIM_PIECE") ? (size_t)atol(getenv("FAULTSIM_PIECE")) : 64u;
    pepfap_err_t r;
    if (fbaio_init(&io, integrity ? PEPFAP_FBADEC_INTEGRITY : 0u, 2048) != 0)
        return -1;
    while (!io.done) {
        size_t piece = len - off < chunk ? len - off : chunk;
        if (piece == 0)
            fbaio_finish(&io);
        fbaio_push(&io, b + off, piece);
        off += piece;
        while ((r = fbaio_next(&io, &f, NULL)) != PEPFAP_NEED_INPUT)
            if (r == PEPFAP_FRAME && fbaio_push_frame(&out->f, &out->n, &out->cap, &f) != 0)
                exit(3);
    }
    out->errors = fbaio_stats(&io)->errors;
    out->resyncs = fbaio_stats(&io)->resyncs;
    fbaio_free(&io);
    return 0;
}

typedef struct {
    unsigned long flips, drops, dups, cuts, touched, received, passed_bad, lost_clean, worst_resync,
        servo_bad, out_of_range, dec_errors, dec_resyncs, fault_events, late_resyncs, very_late_resyncs;
} result_t;

/* Corrupts s into *out; touched[i] = 1 if frame i lost or changed a byte (or its look-ahead). */
static uint8_t *corrupt(const stream_t *s, const faults_t *fl, uint8_t *touched, size_t *out_len,
                        result_t *res)
{
    uint8_t *o = malloc(s->len * 2 + 16);
    size_t i, m = 0, fr = 0;
    unsigned long cut_left = 0;
    if (!o)
        exit(3);
    for (i = 0; i < s->len; i++) {
        uint8_t c = s->bytes[i];
        int hit = 0, b;
        while (fr < s->frames && i >= s->frame_end[fr])
            fr++;
        if (cut_left) {
            cut_left--;
            hit = 1;
        } else if (fl->cut > 0 && rnd() < fl->cut) {
            res->cuts++;
            cut_left = fl->cut_len ? fl->cut_len - 1 : 0;
            hit = 1;
        } else if (fl->drop > 0 && rnd() < fl->drop) {
            res->drops++;
            hit = 1;
        } else {
            for (b = 0; b < 8; b++)
                if (fl->flip > 0 && rnd() < fl->flip) {
                    c ^= (uint8_t)(1u << b);
                    res->flips++;
                    hit = 1;
                }
            o[m++] = c;
            if (fl->dup > 0 && rnd() < fl->dup) {
                o[m++] = c;
                res->dups++;
                hit = 1;
            }
        }
        if (hit) {
            res->fault_events++;
            if (getenv("FAULTSIM_DEBUG"))
                fprintf(stderr, "fault at byte %zu: frame %zu [%zu, %zu)\n", i, fr, fr ? s->frame_end[fr - 1] : 0,
                        fr < s->frames ? s->frame_end[fr] : s->len);
            /* This byte belongs to frame fr (or the end code); it is also the look-ahead of
             * frame fr - 1 when it lies in the first 2 bytes of frame fr. */
            if (fr < s->frames)
                touched[fr] = 1;
            if (fr > 0 && fr <= s->frames && i < s->frame_end[fr - 1] + 3)
                touched[fr - 1] = 1;
        }
    }
    *out_len = m;
    return o;
}

/* Matches received frames to sent ones in order. got_idx[k] = index of the sent frame received
 * as received frame k, or -1 (bad). */
static void classify(const frames_t *sent, const frames_t *got, const stream_t *s, const uint8_t *touched,
                     unsigned intra_period, result_t *res)
{
    uint8_t *arrived = calloc(sent->n + 1, 1);
    size_t k, p = 0, i;
    pepfap_servo_t servo;
    uint16_t prev[PEPFAP_SERVO_MAX_CHANNELS];
    const pepfap_servo_map_t *map = &pepfap_servo_hobby_face;
    (void)s;
    for (k = 0; k < got->n; k++) {
        /* --link: a receiver that lost the range tables (a flip can turn the plane start code's
         * 0xBB into an object start code 0xBA, which restarts the stream) waits for the next
         * table frame, and the table frames can be hit in a row: a wider window */
        size_t j, lim = p + 4 * (size_t)(intra_period ? intra_period : 1) + (link_mode ? 1000u : 200u);
        int found = -1;
        unsigned n;
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
            int32_t lo, hi;
            if (pepfap_fap_is_set(&got->f[k], n) && pepfap_fap_limits(n, &lo, &hi) == PEPFAP_OK &&
                (got->f[k].value[n - 1] < lo || got->f[k].value[n - 1] > hi))
                res->out_of_range++;
        }
        for (j = p; j < sent->n && j < lim; j++)
            if (same_frame(&got->f[k], &sent->f[j])) {
                found = (int)j;
                break;
            }
        if (found < 0) {
            res->passed_bad++;
            continue;
        }
        arrived[found] = 1;
        p = (size_t)found + 1;
    }
    res->received = got->n;
    /* Lost clean frames: untouched, and every frame back to (and including) the last intra
     * frame untouched too. */
    {
        int chain_ok = 0;
        for (i = 0; i < sent->n; i++) {
            if (s->is_intra[i])
                chain_ok = !touched[i];
            else if (touched[i])
                chain_ok = 0;
            if (touched[i])
                res->touched++;
            if (chain_ok && !touched[i] && !arrived[i]) {
                res->lost_clean++;
                if (getenv("FAULTSIM_DEBUG"))
                    fprintf(stderr, "lost clean frame %zu (touched: %d %d | %d %d; arrived %d %d | %d %d)\n", i,
                            i > 1 ? touched[i - 2] : -1, i > 0 ? touched[i - 1] : -1, touched[i + 1],
                            i + 2 < sent->n ? touched[i + 2] : -1, i > 1 ? arrived[i - 2] : -1,
                            i > 0 ? arrived[i - 1] : -1, arrived[i + 1], i + 2 < sent->n ? arrived[i + 2] : -1);
            }
        }
    }
    /* Resync: after each run of touched frames ending at t, the receiver must be back by the
     * first untouched intra frame k after t: the first arrival after t is at most k. The delay
     * reported is that first arrival minus t, in frame periods. */
    for (i = 0; i < sent->n; i++)
        if (touched[i] && (i + 1 >= sent->n || !touched[i + 1])) {
            size_t j = i + 1, clean_intra = i + 1, second;
            while (clean_intra < sent->n && !(s->is_intra[clean_intra] && !touched[clean_intra]))
                clean_intra++;
            second = clean_intra + 1;
            while (second < sent->n && !(s->is_intra[second] && !touched[second]))
                second++;
            while (j < sent->n && !arrived[j])
                j++;
            if (j < sent->n && j - i > res->worst_resync)
                res->worst_resync = (unsigned long)(j - i);
            if (clean_intra < sent->n && j > clean_intra)
                res->late_resyncs++;
            if (second < sent->n && j > second)
                res->very_late_resyncs++;
        }
    /* Servo: one update per sent frame period; NULL when nothing (good) arrived for it. */
    if (pepfap_servo_init(&servo, map) == PEPFAP_OK) {
        size_t gk = 0;
        memcpy(prev, servo.pulse_us, sizeof prev);
        for (i = 0; i < sent->n; i++) {
            const pepfap_fap_frame_t *f = NULL;
            unsigned c;
            if (arrived[i]) {
                while (gk < got->n && !same_frame(&got->f[gk], &sent->f[i]))
                    gk++;
                if (gk < got->n)
                    f = &got->f[gk++];
            }
            if (pepfap_servo_update(&servo, f) < 0)
                res->servo_bad++;
            for (c = 0; c < map->count; c++) {
                const pepfap_servo_channel_t *ch = &map->channel[c];
                uint16_t now = servo.pulse_us[c];
                unsigned step = now > prev[c] ? (unsigned)(now - prev[c]) : (unsigned)(prev[c] - now);
                if ((ch->slew_us && step > ch->slew_us) || now < ch->min_us || now > ch->max_us)
                    res->servo_bad++;
                prev[c] = now;
            }
        }
    } else
        res->servo_bad++;
    free(arrived);
}

int main(int argc, char **argv)
{
    pepfap_fba_config_t cfg;
    static pepfap_fba_ranges_t ranges;
    faults_t fl;
    size_t frames = 2760;
    unsigned long seed = 1, runs = 1, r;
    int check = 0, strict = 0, quiet = 0, i, fail = 0, integrity;
    stream_t s;
    frames_t sent;
    result_t total;

    memset(&fl, 0, sizeof fl);
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : "0";
        if (strcmp(a, "--inter") == 0)
            cfg.profile = PEPFAP_FBA_INTER;
        else if (strcmp(a, "--link") == 0)
            link_mode = 1;
        else if (strcmp(a, "--no-integrity") == 0)
            cfg.flags = PEPFAP_FBA_START_CODES;
        else if (strcmp(a, "--check") == 0)
            check = 1;
        else if (strcmp(a, "--strict") == 0)
            check = strict = 1;
        else if (strcmp(a, "--quiet") == 0)
            quiet = 1;
        else if (strcmp(a, "--intra-period") == 0 && ++i)
            cfg.intra_period = (uint16_t)atoi(v);
        else if (strcmp(a, "--frames") == 0 && ++i)
            frames = (size_t)atol(v);
        else if (strcmp(a, "--seed") == 0 && ++i)
            seed = strtoul(v, NULL, 10);
        else if (strcmp(a, "--runs") == 0 && ++i)
            runs = strtoul(v, NULL, 10);
        else if (strcmp(a, "--flip") == 0 && ++i)
            fl.flip = atof(v);
        else if (strcmp(a, "--drop") == 0 && ++i)
            fl.drop = atof(v);
        else if (strcmp(a, "--dup") == 0 && ++i)
            fl.dup = atof(v);
        else if (strcmp(a, "--cut") == 0 && ++i && sscanf(v, "%lf:%lu", &fl.cut, &fl.cut_len) == 2)
            ;
        else {
            fprintf(stderr, "faultsim: bad option %s\n", a);
            return 2;
        }
    }
    if (link_mode) {
        cfg.fap_quant = 8;
        cfg.table_period = 50;
        if (pepfap_fba_pep_ranges(8, 1, &ranges) != PEPFAP_OK)
            return 1;
        ranges.intra_max[64] = ranges.intra_min[64] = 15; /* the watermark FAP 65: 112 levels */
        cfg.ranges = &ranges;
    }
    integrity = (cfg.flags & PEPFAP_FBA_INTEGRITY) != 0;
    memset(&s, 0, sizeof s);
    memset(&sent, 0, sizeof sent);
    if (encode(&cfg, frames, &s) != 0 || decode(s.bytes, s.len, integrity, &sent) != 0) {
        fprintf(stderr, "faultsim: encoding or the clean decode failed\n");
        return 1;
    }
    if (sent.n != s.frames || sent.errors) {
        fprintf(stderr, "faultsim: the clean stream decodes to %zu of %zu frames (%lu errors)\n", sent.n,
                s.frames, sent.errors);
        return 1;
    }
    memset(&total, 0, sizeof total);
    for (r = 0; r < runs; r++) {
        uint8_t *touched = calloc(s.frames + 1, 1), *bad;
        size_t bad_len;
        frames_t got;
        result_t res;
        memset(&res, 0, sizeof res);
        memset(&got, 0, sizeof got);
        rng = 0x9E3779B97F4A7C15ull ^ ((seed + r) * 0xD1B54A32D192ED03ull);
        bad = corrupt(&s, &fl, touched, &bad_len, &res);
        if (getenv("FAULTSIM_DUMP")) {
            FILE *df = fopen("faultsim_clean.fba", "wb"), *db = fopen("faultsim_bad.fba", "wb");
            if (df && db) {
                fwrite(s.bytes, 1, s.len, df);
                fwrite(bad, 1, bad_len, db);
            }
            if (df)
                fclose(df);
            if (db)
                fclose(db);
        }
        if (decode(bad, bad_len, integrity, &got) != 0)
            return 1;
        classify(&sent, &got, &s, touched, cfg.profile == PEPFAP_FBA_INTER ? cfg.intra_period : 1u, &res);
        res.dec_errors = got.errors;
        res.dec_resyncs = got.resyncs;
#define ADD(x) total.x += res.x
        ADD(flips); ADD(drops); ADD(dups); ADD(cuts); ADD(touched); ADD(received); ADD(passed_bad);
        ADD(lost_clean); ADD(servo_bad); ADD(out_of_range); ADD(dec_errors); ADD(dec_resyncs);
        ADD(fault_events); ADD(late_resyncs); ADD(very_late_resyncs);
        if (res.worst_resync > total.worst_resync)
            total.worst_resync = res.worst_resync;
        free(touched);
        free(bad);
        free(got.f);
    }
    {
        unsigned long period = cfg.profile == PEPFAP_FBA_INTER ? cfg.intra_period : 1u;
        if (!quiet)
            printf("faultsim: %s%s, integrity %s, %lu run(s) x %zu frames (%zu bytes, %.1f bytes/frame); "
                   "flip %g/bit drop %g dup %g cut %g:%lu\n"
                   "  faults: %lu bit flips, %lu dropped, %lu duplicated, %lu cuts; frames touched %lu\n"
                   "  received %lu; corrupted frames passed on %lu; clean frames lost %lu; "
                   "decoder errors %lu, resyncs %lu\n"
                   "  worst resync %lu frame periods (intra period %lu); resyncs after the next clean intra "
                   "frame %lu, after the second %lu; values out of range %lu; servo limit/slew violations %lu\n",
                   cfg.profile == PEPFAP_FBA_INTER ? "inter" : "intra-only",
                   link_mode ? " (the demo link: q 8, fitted ranges every 50, symmetric)" : "",
                   integrity ? "CRC-16" : "none", runs, s.frames, s.len, (double)s.len / (double)s.frames, fl.flip, fl.drop, fl.dup, fl.cut,
                   fl.cut_len, total.flips, total.drops, total.dups, total.cuts, total.touched, total.received,
                   total.passed_bad, total.lost_clean, total.dec_errors, total.dec_resyncs, total.worst_resync,
                   period, total.late_resyncs, total.very_late_resyncs, total.out_of_range, total.servo_bad);
        if (check && (total.passed_bad || total.out_of_range || total.servo_bad || total.very_late_resyncs ||
                      (strict && (total.lost_clean || total.late_resyncs)))) {
            fprintf(stderr, "faultsim: CHECK FAILED\n");
            fail = 1;
        }
    }
    free(s.bytes);
    free(s.frame_end);
    free(s.is_intra);
    free(sent.f);
    return fail;
}
