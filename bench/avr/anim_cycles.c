/* SPDX-License-Identifier: Zlib */
/*
 * Cycles of pepfap_anim_tick() on the ATmega328P under simavr (make bench-anim-avr): 10,000
 * ticks at 25 fps (6 minutes 40 s) with every idle layer on, a transition per region every
 * 2 s (all four easing cases), and speech for the first 3 s of every 8 (the costly path).
 * Timer1 at prescaler 1 counts CPU cycles (up to 65,535 per tick: an overflow reads as
 * "overflow 1"). Prints "ANIM ticks N max C mean C worst-tick K sizeof S overflow F hash H" on
 * UART0; H is a hash of every output frame (not timed), the same as long as the output is
 * (src/anim.c of session 4: idle 84453586, idle_speech 930833166, all 1871619416, forced
 * 1942426524, regions 2925524057).
 *
 * FORCE_EVENTS=1 (the load "forced"): the all load, and every 50 ticks, 6 ticks into each
 * transition (and, one time in four, in the coarticulated last 80 ms of a viseme), a blink and a
 * saccade made to start in the same tick (the private waits of a planned blink and a running
 * fixation set to 1): the costliest events of the idle layers on top of each other, which the
 * random schedule only rarely lines up. Its max is the figure to hold against the per-tick
 * target. SEPARATE=1 (the load "regions"): forced, but the four regions started one tick apart,
 * each with its own expression, curve and duration (four clocks, four curves, four runs).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/avr_mcu_section.h>

#include "pepfap_anim.h"
#include "sim_uart.h" /* putc0, putu */

AVR_MCU(16000000UL, "atmega328p");
#ifndef NO_TRANS
#define NO_TRANS 0
#endif
#ifndef NO_SPEECH
#define NO_SPEECH 0
#endif
#ifndef FORCE_EVENTS
#define FORCE_EVENTS 0
#endif
#ifndef SEPARATE
#define SEPARATE 0
#endif

static pepfap_anim_t anim;
static const pepfap_viseme_key_t phrase[] = {{1, 0}, {10, 120}, {1, 280}, {10, 400}, {1, 600}, {10, 720},
                                              {7, 880}, {11, 1000}, {12, 1300}, {13, 1700}, {14, 2100}, {0, 2600}};

int main(void)
{
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t out;
    uint32_t k, max = 0, sum = 0, worst = 0, overflow = 0, hash = 2166136261u;
    UCSR0B = _BV(TXEN0);
    pepfap_anim_config_default(&cfg);
    cfg.seed = 7;
#ifdef IDLE
    cfg.idle = IDLE;
#endif
    if (pepfap_anim_init(&anim, &cfg) != PEPFAP_OK)
        goto out;
    for (k = 0; k < 10000u; k++) {
        uint16_t c;
        if (k % 50u == 0u && !NO_TRANS && !SEPARATE) {
            pepfap_expression_id_t e = (pepfap_expression_id_t)(1u + (k / 50u) % 7u);
            if (pepfap_anim_expression(&anim, e, 16384, PEPFAP_REGION_ALL, 800, (pepfap_ease_t)((k / 50u) % 3u)) < 0)
                goto out;
        }
        if (k % 50u < 4u && SEPARATE) { /* region k % 50 alone, each its own expression, curve, time */
            unsigned r = (unsigned)(k % 50u);
            pepfap_expression_id_t e = (pepfap_expression_id_t)(1u + (k / 50u + r) % 7u);
            if (pepfap_anim_expression(&anim, e, 16384, 1u << r, 700u + 40u * r, (pepfap_ease_t)((k / 50u + r) % 3u)) < 0)
                goto out;
        }
        if (k % 200u == 0u && !NO_SPEECH && pepfap_anim_say(&anim, phrase, 12) != PEPFAP_OK)
            goto out;
        if (FORCE_EVENTS && k % 50u == 6u) {
            /* brought forward: a blink planned and waiting, a fixation drawn and running */
            if (!anim.blink_pos && anim.blink_close && anim.blink_wait >= 2u && anim.blink_wait != 65535u)
                anim.blink_wait = 1;
            if (!anim.saccade_pos && anim.saccade_wait >= 2u)
                anim.saccade_wait = 1;
        }
        TCCR1B = 0;
        TCNT1 = 0;
        TIFR1 = _BV(TOV1);
        TCCR1B = _BV(CS10);
        if (pepfap_anim_tick(&anim, &out) != PEPFAP_OK)
            goto out;
        c = TCNT1;
        TCCR1B = 0;
        if (TIFR1 & _BV(TOV1))
            overflow = 1;
        {
            /* FNV-1a over the frame's values (untimed): a faster tick must print the same hash */
            const pepfap_q14_t *v = out.value;
            unsigned i;
            for (i = 0; i < PEPFAP_NUM_PEPS + PEPFAP_NUM_SIDED_PEPS; i++)
                hash = (hash ^ (uint16_t)(i < PEPFAP_NUM_PEPS ? v[i] : out.right[i - PEPFAP_NUM_PEPS])) * 16777619u;
        }
        sum += c;
        if (c > max) {
            max = c;
            worst = k;
        }
    }
    putu("ANIM ticks ", k);
    putu(" max ", max);
    putu(" mean ", sum / k);
    putu(" sum ", sum);
    putu(" worst-tick ", worst);
    putu(" sizeof ", sizeof anim);
    putu(" overflow ", overflow);
    putu(" hash ", hash);
    putc0('\n');
out:
    putc0('\n');
    cli();
    sleep_mode();
    return 0;
}
