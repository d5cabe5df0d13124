/* SPDX-License-Identifier: Zlib */
/* The serial demo's frame loop, as firmware writes it: one frame per period, from the expression
 * script through pep_to_fap() and the FBA encoder to the UART. Target-independent: the UART and
 * the frame timer are behind demo_port_t (port.h). */
#include <string.h>

#include "port.h"
#include "script.h"

void demo_config_default(demo_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    pepfap_fba_config_default(&cfg->enc);
    cfg->enc.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg->enc.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY; /* resync + CRC on the link */
    cfg->enc.frame_rate = 25;
    /* fap_quant 8: steps of 8 units (16 on the lips and brows, 32 on the jaw, 0.6 degree of eye
     * rotation), far below what the servos or the renderer resolve; 1 bit per FAP less for each
     * doubling. The range tables every 2 s: a receiver that starts late reads the stream from
     * the next table frame on (SPEC.md "Firmware ranges"). */
    cfg->enc.fap_quant = 8;
    cfg->enc.table_period = 50;
    cfg->fitted = 1;
    cfg->symmetric = 1;
}

static pepfap_err_t stop(demo_result_t *res, pepfap_err_t err, uint8_t where)
{
    res->err = err;
    res->where = where;
    return err;
}

pepfap_err_t demo_run(const demo_config_t *cfg, const demo_port_t *port, demo_result_t *res)
{
    script_player_t script;
    pepfap_pep_frame_t pep;
    pepfap_fap_frame_t fap;
    pepfap_fba_enc_t enc;
    pepfap_fba_config_t enc_cfg = cfg->enc;
    pepfap_fba_ranges_t ranges; /* 272 bytes, alive as long as the encoder */
    uint8_t out[DEMO_OUT_BYTES];
    size_t len;
    pepfap_err_t r;

    memset(res, 0, sizeof *res);
    if (cfg->fitted) {
        r = pepfap_fba_pep_ranges(enc_cfg.fap_quant, enc_cfg.inter_range, &ranges);
        if (r < 0)
            return stop(res, r, DEMO_AT_ENCODER);
        enc_cfg.ranges = &ranges;
    }
    r = pepfap_fba_enc_init(&enc, &enc_cfg, cfg->enc_work, cfg->enc_work_words);
    if (r < 0)
        return stop(res, r, DEMO_AT_ENCODER);
    script_begin(&script, cfg->script, cfg->enc.frame_rate);
    while (cfg->max_frames == 0 || res->frames < cfg->max_frames) {
        r = script_next(&script, &pep);
        if (r == PEPFAP_END && cfg->loop && script.produced) {
            script_begin(&script, cfg->script, cfg->enc.frame_rate);
            continue;
        }
        if (r == PEPFAP_END)
            break;
        if (r < 0) {
            res->line = script.line;
            return stop(res, r, DEMO_AT_SCRIPT);
        }
        /* A script that sets one side on its own drives the sides separately (no symmetry). */
        r = pep_to_fap(&pep, script.sided ? PEPFAP_COUPLING : PEPFAP_DEFAULT_OPTIONS, &fap);
        if (r < 0)
            return stop(res, r, DEMO_AT_PEP);
        if (cfg->symmetric && !script.sided)
            (void)pepfap_fap_lr_drop_right(&fap);
        r = pepfap_fba_enc_frame(&enc, &fap, out, sizeof out, &len);
        if (r < 0)
            return stop(res, r, DEMO_AT_ENCODER);
        port->wait_frame(port->ctx);
        if (port->write(port->ctx, out, len) != 0)
            return stop(res, PEPFAP_ERR_STATE, DEMO_AT_PORT);
        if (port->sent)
            port->sent(port->ctx, &fap, out, len);
        res->frames++;
        res->bytes += (uint32_t)len;
    }
    r = pepfap_fba_enc_end(&enc, out, sizeof out, &len);
    if (r < 0)
        return stop(res, r, DEMO_AT_ENCODER);
    if (port->write(port->ctx, out, len) != 0)
        return stop(res, PEPFAP_ERR_STATE, DEMO_AT_PORT);
    if (port->sent)
        port->sent(port->ctx, NULL, out, len);
    res->bytes += (uint32_t)len;
    return PEPFAP_OK;
}
