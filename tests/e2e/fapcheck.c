/* SPDX-License-Identifier: Zlib */
/* fapcheck: compares what a listener received (GOT.fap) with what the sender sent (its --dump
 * files, in the order they were sent) and checks what a servo would have done with it.
 *
 *   fapcheck GOT.fap SENT.fap [SENT2.fap ...] [--expect-all] [--max-gap N]
 *
 * Every received frame must equal a sent frame, in order (mask and masked values). It reports
 * received, matched, bad (equal to no sent frame) and missing frames, the longest run of
 * missing frames, values outside the FAP limits, and runs the hobby-face servo mapper over the
 * received frames, checking every step against the channel's slew limit and its pulse limits.
 * Exit 0 when nothing bad was found (and, with --expect-all, nothing is missing; with
 * --max-gap, no run of missing frames is longer than N), else 1. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"
#include "pepfap.h"
#include "same_frame.h"

static int load(const char *path, fapfile_t *f)
{
    fapfile_read_opts_t o;
    fapfile_read_opts_default(&o);
    o.diag = stderr;
    o.name = path;
    if (fapfile_load(path, &o, f) != 0) {
        fprintf(stderr, "fapcheck: cannot read %s\n", path);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    fapfile_t got, one;
    pepfap_fap_frame_t *sent = NULL;
    size_t nsent = 0, k, p = 0, gap = 0, max_gap = 0;
    unsigned long bad = 0, matched = 0, out_of_range = 0, servo_bad = 0;
    long want_gap = -1;
    int expect_all = 0, i, have_got = 0;
    unsigned char *arrived;
    pepfap_servo_t servo;
    uint16_t prev[PEPFAP_SERVO_MAX_CHANNELS];

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--expect-all") == 0)
            expect_all = 1;
        else if (strcmp(argv[i], "--max-gap") == 0 && i + 1 < argc)
            want_gap = atol(argv[++i]);
        else if (!have_got) {
            if (load(argv[i], &got) != 0)
                return 1;
            have_got = 1;
        } else {
            if (load(argv[i], &one) != 0)
                return 1;
            sent = realloc(sent, (nsent + one.count + 1) * sizeof *sent);
            if (!sent)
                return 1;
            memcpy(sent + nsent, one.frames, one.count * sizeof *sent);
            nsent += one.count;
            fapfile_free(&one);
        }
    }
    if (!have_got || !nsent) {
        fprintf(stderr, "usage: fapcheck GOT.fap SENT.fap [SENT2.fap ...] [--expect-all] [--max-gap N]\n");
        return 2;
    }
    arrived = calloc(nsent, 1);
    for (k = 0; k < got.count; k++) {
        size_t j;
        unsigned n;
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
            int32_t lo, hi;
            if (pepfap_fap_is_set(&got.frames[k], n) && pepfap_fap_limits(n, &lo, &hi) == PEPFAP_OK &&
                (got.frames[k].value[n - 1] < lo || got.frames[k].value[n - 1] > hi))
                out_of_range++;
        }
        for (j = p; j < nsent; j++)
            if (same_frame(&got.frames[k], &sent[j]))
                break;
        if (j == nsent) {
            bad++;
            continue;
        }
        arrived[j] = 1;
        matched++;
        p = j + 1;
    }
    for (k = 0; k < nsent; k++) {
        gap = arrived[k] ? 0 : gap + 1;
        if (gap > max_gap)
            max_gap = gap;
    }
    /* What a servo does with it: one update per received frame (the listener passes on only
     * good frames); every step within the slew limit, every pulse within the limits. */
    if (pepfap_servo_init(&servo, &pepfap_servo_hobby_face) != PEPFAP_OK)
        servo_bad++;
    else {
        memcpy(prev, servo.pulse_us, sizeof prev);
        for (k = 0; k < got.count; k++) {
            unsigned c;
            if (pepfap_servo_update(&servo, &got.frames[k]) < 0)
                servo_bad++;
            for (c = 0; c < pepfap_servo_hobby_face.count; c++) {
                const pepfap_servo_channel_t *ch = &pepfap_servo_hobby_face.channel[c];
                uint16_t now = servo.pulse_us[c];
                unsigned step = now > prev[c] ? (unsigned)(now - prev[c]) : (unsigned)(prev[c] - now);
                if (step > ch->slew_us || now < ch->min_us || now > ch->max_us)
                    servo_bad++;
                prev[c] = now;
            }
        }
    }
    printf("fapcheck: sent %zu received %zu matched %lu bad %lu missing %lu longest_gap %zu "
           "out_of_range %lu servo_violations %lu\n",
           nsent, got.count, matched, bad, (unsigned long)(nsent - matched), max_gap, out_of_range, servo_bad);
    free(arrived);
    free(sent);
    fapfile_free(&got);
    if (bad || out_of_range || servo_bad || (expect_all && matched != nsent) ||
        (want_gap >= 0 && (long)max_gap > want_gap)) {
        fprintf(stderr, "fapcheck: FAILED\n");
        return 1;
    }
    return 0;
}
