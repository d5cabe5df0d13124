/* SPDX-License-Identifier: Zlib */
/* The serial demo's frame loop, as firmware writes it: one frame per period, from the expression
 * script through the animation layer (pepfap_anim: idle blinks and glances, speech from the
 * script's viseme tracks) and pep_to_fap() and the FBA encoder to the UART. Target-independent: the UART and
 * the frame timer are behind demo_port_t (port.h).
 *
 * The encoder: the firmware link encoder (pepfap_fba_link.h) wherever the configuration is one
 * it codes (INTRA_ONLY, fap_quant 1, 2, 4 or 8, start codes / CRC), the general one otherwise
 * (the INTER profile, other fap_quants, --sc-intra ...): the same bytes either way. A build with
 * DEMO_LINK_PROFILE set (the ATmega328P: mk/demo.mk) links the link encoder with that one profile
 * only, and no general encoder (flash). */
#include <string.h>

#include "pepfap_anim.h"
#include "pepfap_fba_link.h"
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

/* DEMO_ANIM 0 builds the frame loop without the animation layer (about 6 KB less flash on AVR):
 * "idle" and "visemes" lines are then read and ignored, the frames are the script's. */
#ifndef DEMO_ANIM
#define DEMO_ANIM 1
#endif

#if DEMO_ANIM
/* The animation layer for the script's "idle" state: every idle layer or none; seeded alike on
 * every target, so the host, the AVR and the Cortex-M builds send the same bytes. */
static pepfap_err_t anim_start(pepfap_anim_t *anim, uint8_t fps, uint8_t idle)
{
    pepfap_anim_config_t ac;
    pepfap_anim_config_default(&ac);
    ac.fps = fps;
    ac.idle = idle ? (uint8_t)PEPFAP_IDLE_ALL : 0u;
    ac.seed = 2026u;
    return pepfap_anim_init(anim, &ac);
}

/* The script's face is the animation's base (reached at once: the script eases its own
 * targets); idle and speech go on top. With idle off and no speech the frame is the script's,
 * bit for bit. An "idle" line starts the layer afresh. */
static pepfap_err_t anim_frame(pepfap_anim_t *anim, script_player_t *script, pepfap_pep_frame_t *pep)
{
    pepfap_err_t r;
    if (script->idle_changed) {
        script->idle_changed = 0;
        r = anim_start(anim, script->fps, script->idle);
        if (r < 0)
            return r;
    }
    if (script->say) {
        script->say = 0;
        r = pepfap_anim_say(anim, script->track, script->ntrack);
        if (r < 0)
            return r;
    }
    r = pepfap_anim_target(anim, pep, PEPFAP_REGION_ALL, 0, PEPFAP_EASE_LINEAR);
    return r < 0 ? r : pepfap_anim_tick(anim, pep);
}
#else
typedef int pepfap_demo_no_anim_t;
#define anim_start(anim, fps, idle) ((void)(anim), PEPFAP_OK)
#define anim_frame(anim, script, pep) ((void)(anim), PEPFAP_OK)
#endif

/* ---- the encoder: the link encoder where it applies, else the general one ---------------- */
#ifdef DEMO_LINK_PROFILE
#define DEMO_GENERAL 0
#else
#define DEMO_GENERAL 1
#endif

typedef struct {
    pepfap_fba_link_t link;
#if DEMO_GENERAL
    uint8_t general;            /* 1: the general encoder */
    pepfap_fba_enc_t enc;
    pepfap_fba_ranges_t ranges; /* 272 bytes, alive as long as the encoder */
#endif
} demo_coder_t;

/* The link profile for this configuration, NULL if the link encoder does not code it. */
static const pepfap_fba_link_profile_t *link_profile(const demo_config_t *cfg)
{
    if (cfg->enc.profile != PEPFAP_FBA_INTRA_ONLY || cfg->enc.keep_tables != 0u ||
        (cfg->enc.flags & ~(unsigned)(PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY)))
        return NULL;
#ifdef DEMO_LINK_PROFILE
    return cfg->enc.fap_quant == DEMO_LINK_QUANT && cfg->fitted == DEMO_LINK_FITTED ? &DEMO_LINK_PROFILE : NULL;
#else
    switch (cfg->enc.fap_quant) {
    case 1: return cfg->fitted ? &pepfap_fba_link_q1_fitted : &pepfap_fba_link_q1;
    case 2: return cfg->fitted ? &pepfap_fba_link_q2_fitted : &pepfap_fba_link_q2;
    case 4: return cfg->fitted ? &pepfap_fba_link_q4_fitted : &pepfap_fba_link_q4;
    case 8: return cfg->fitted ? &pepfap_fba_link_q8_fitted : &pepfap_fba_link_q8;
    default: return NULL;
    }
#endif
}

static pepfap_err_t coder_init(demo_coder_t *c, const demo_config_t *cfg)
{
    pepfap_fba_link_config_t lc;
    lc.profile = link_profile(cfg);
    lc.frame_rate = cfg->enc.frame_rate;
    lc.flags = cfg->enc.flags;
    lc.table_period = cfg->enc.table_period;
#if DEMO_GENERAL
    c->general = lc.profile == NULL;
    if (c->general) {
        pepfap_fba_config_t enc_cfg = cfg->enc;
        if (cfg->fitted) {
            pepfap_err_t r = pepfap_fba_pep_ranges(enc_cfg.fap_quant, enc_cfg.inter_range, &c->ranges);
            if (r < 0)
                return r;
            enc_cfg.ranges = &c->ranges;
        }
        return pepfap_fba_enc_init(&c->enc, &enc_cfg, cfg->enc_work, cfg->enc_work_words);
    }
#endif
    return pepfap_fba_link_init(&c->link, &lc);
}

static pepfap_err_t coder_frame(demo_coder_t *c, const pepfap_fap_frame_t *fap, uint8_t *out, size_t cap, size_t *len)
{
#if DEMO_GENERAL
    if (c->general)
        return pepfap_fba_enc_frame(&c->enc, fap, out, cap, len);
#endif
    return pepfap_fba_link_frame(&c->link, fap, out, cap, len);
}

static pepfap_err_t coder_end(demo_coder_t *c, uint8_t *out, size_t cap, size_t *len)
{
#if DEMO_GENERAL
    if (c->general)
        return pepfap_fba_enc_end(&c->enc, out, cap, len);
#endif
    return pepfap_fba_link_end(&c->link, out, cap, len);
}

pepfap_err_t demo_run(const demo_config_t *cfg, const demo_port_t *port, demo_result_t *res)
{
    script_player_t script;
#if DEMO_ANIM
    pepfap_anim_t anim;
#else
    pepfap_demo_no_anim_t anim = 0;
#endif
    pepfap_pep_frame_t pep;
    pepfap_fap_frame_t fap;
    demo_coder_t coder;
    uint8_t out[DEMO_OUT_BYTES];
    size_t len;
    pepfap_err_t r;

    memset(res, 0, sizeof *res);
    r = coder_init(&coder, cfg);
    if (r < 0)
        return stop(res, r, DEMO_AT_ENCODER);
    script_begin(&script, cfg->script, cfg->enc.frame_rate);
    r = anim_start(&anim, script.fps, 0);
    if (r < 0)
        return stop(res, r, DEMO_AT_PEP);
    while (cfg->max_frames == 0 || res->frames < cfg->max_frames) {
        r = script_next(&script, &pep);
        if (r == PEPFAP_END && cfg->loop && script.produced) {
            script_begin(&script, cfg->script, cfg->enc.frame_rate);
            r = anim_start(&anim, script.fps, 0); /* idle off again, as the script starts */
            if (r < 0)
                return stop(res, r, DEMO_AT_PEP);
            continue;
        }
        if (r == PEPFAP_END)
            break;
        if (r < 0) {
            res->line = script.line;
            return stop(res, r, DEMO_AT_SCRIPT);
        }
        r = anim_frame(&anim, &script, &pep);
        if (r < 0)
            return stop(res, r, DEMO_AT_PEP);
        /* A script that sets one side on its own drives the sides separately (no symmetry). */
        r = pep_to_fap(&pep, script.sided ? PEPFAP_COUPLING : PEPFAP_DEFAULT_OPTIONS, &fap);
        if (r < 0)
            return stop(res, r, DEMO_AT_PEP);
        if (cfg->symmetric && !script.sided)
            (void)pepfap_fap_lr_drop_right(&fap);
        r = coder_frame(&coder, &fap, out, sizeof out, &len);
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
    r = coder_end(&coder, out, sizeof out, &len);
    if (r < 0)
        return stop(res, r, DEMO_AT_ENCODER);
    if (port->write(port->ctx, out, len) != 0)
        return stop(res, PEPFAP_ERR_STATE, DEMO_AT_PORT);
    if (port->sent)
        port->sent(port->ctx, NULL, out, len);
    res->bytes += (uint32_t)len;
    return PEPFAP_OK;
}
