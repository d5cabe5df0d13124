/* SPDX-License-Identifier: Zlib */
/*
 * Foreign streams for the spec model: every shared .fap file through tests/fba_foreign.h's
 * encoder (written from the spec alone), range tables fitted to each intra period and fitted to
 * the intra frame only (inter reconstructions then leave the intra range), several fap_quant and
 * intra periods. Writes DIR/fNNN.fba + fNNN.txt in rt_random's format: per frame the value each
 * coded FAP was encoded from (X) and what the foreign encoder says the reference decoder outputs
 * (D). `fba_ref.py check-rt DIR` decodes them and checks both: so the expectations of
 * tests/test_fba_foreign.c and tests/pending/test_fba_foreign_dec.c are checked by a second,
 * independent decoder.
 *
 *     fe_dump DIR FILE.fap...
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>

#include "fapfile.h"
#include "fba_foreign.h"

int main(int argc, char **argv)
{
    static const unsigned qs[] = {0, 1, 2, 4, 7, 16, 31}, periods[] = {25, 0, 10};
    unsigned streams = 0, skipped = 0;
    int a;
    if (argc < 3) {
        fprintf(stderr, "usage: fe_dump DIR FILE.fap...\n");
        return 2;
    }
    for (a = 2; a < argc; a++) {
        fapfile_t f;
        fapfile_read_opts_t o;
        unsigned c;
        fapfile_read_opts_default(&o);
        o.clamp = 0;
        o.diag = stderr;
        if (fapfile_load(argv[a], &o, &f) != 0)
            return 1;
        for (c = 0; c < 2 * 7; c++) {
            fe_opts_t fo;
            tw_t w;
            pepfap_fap_frame_t *expect = calloc(f.count, sizeof *expect), *given = calloc(f.count, sizeof *given);
            char path[1200];
            FILE *out;
            size_t k;
            unsigned n;
            fo.fit = (int)(c % 2);
            fo.q = qs[(c / 2 + (unsigned)a) % 7];
            fo.period = periods[(c + (unsigned)a) % 3];
            fo.start_codes = (int)((c / 2) % 2);
            tw_init(&w, (uint32_t)(f.count * 600 + 64));
            (void)fe_encode_x(f.frames, f.count, &fo, &w, expect, given);
            if (fe_hazards) { /* not readable by the reference decoder (spec 14.6) */
                skipped++;
                tw_free(&w);
                free(expect);
                free(given);
                continue;
            }
            snprintf(path, sizeof path, "%s/f%03u.fba", argv[1], streams);
            out = fopen(path, "wb");
            if (!out || fwrite(w.buf, 1, tw_bytes(&w), out) != tw_bytes(&w) || fclose(out) != 0)
                return 1;
            snprintf(path, sizeof path, "%s/f%03u.txt", argv[1], streams);
            out = fopen(path, "w");
            if (!out)
                return 1;
            fprintf(out, "C q=%u profile=1 integrity=0 frames=%zu file=%s fit=%s period=%u\n", fo.q, f.count,
                    argv[a], fo.fit ? "iframe" : "period", fo.period);
            for (k = 0; k < f.count; k++) {
                fprintf(out, "X 0");
                for (n = 3; n <= 68; n++)
                    if (fe_is_set(&given[k], n))
                        fprintf(out, " %u=%d", n, given[k].value[n - 1]);
                fprintf(out, "\nD");
                for (n = 3; n <= 68; n++)
                    if (fe_is_set(&expect[k], n))
                        fprintf(out, " %u=%d", n, expect[k].value[n - 1]);
                fprintf(out, "\n");
            }
            if (fclose(out) != 0)
                return 1;
            tw_free(&w);
            free(expect);
            free(given);
            streams++;
        }
        fapfile_free(&f);
    }
    printf("fe_dump: %u foreign streams written to %s (%u left out: false stuffing, spec 14.6)\n", streams,
           argv[1], skipped);
    if (skipped * 10 > streams)
        return 1; /* the hazard detector would be hiding too much */
    return 0;
}
