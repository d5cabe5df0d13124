/* SPDX-License-Identifier: Zlib */
/* Issue 14 item 4: every public call with a NULL pointer does what pepfap.h says (PEPFAP_ERR_NULL
 * for the calls that return pepfap_err_t, 0 / NULL / nothing for the others, never a crash), and
 * an encoder or decoder context that was never initialised (zeroed memory) is refused rather
 * than used. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"

static void err_calls_refuse_null(void **state)
{
    pepfap_fap_frame_t f;
    pepfap_pep_frame_t p;
    pepfap_expression_id_t id;
    pepfap_servo_t servo;
    pepfap_fba_enc_t enc;
    pepfap_fba_config_t cfg;
    pepfap_fba_dec_t dec;
    pepfap_fba_dec_config_t dc;
    pepfap_fba_ranges_t ranges;
    uint8_t buf[64], mask[PEPFAP_MASK_BYTES];
    size_t n;
    int32_t lo, hi;
    (void)state;
    memset(&p, 0, sizeof p);
    memset(mask, 0, sizeof mask);
    pepfap_fap_clear(&f);
    assert_int_equal(pepfap_fap_info(3, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fap_limits(3, NULL, &hi), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fap_limits(3, &lo, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_pep_couple(NULL, 0, &p), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_pep_couple(&p, 0, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pep_to_fap(NULL, 0, &f), PEPFAP_ERR_NULL);
    assert_int_equal(pep_to_fap(&p, 0, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)0, PEPFAP_Q14_ONE, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_expression_blend((pepfap_expression_id_t)0, (pepfap_expression_id_t)1, 0, PEPFAP_Q14_ONE, NULL),
                     PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_expression_find(NULL, &id), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_expression_find("joy", NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_servo_init(NULL, &pepfap_servo_hobby_face), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_servo_init(&servo, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_servo_update(NULL, &f), PEPFAP_ERR_NULL);
    pepfap_fba_config_default(&cfg);
    assert_int_equal(pepfap_fba_enc_init(NULL, &cfg, NULL, 0), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_enc_init(&enc, NULL, NULL, 0), PEPFAP_ERR_NULL);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_frame(NULL, &f, buf, sizeof buf, &n), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_enc_frame(&enc, NULL, buf, sizeof buf, &n), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, buf, sizeof buf, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_enc_set_ranges(NULL, &ranges, 0), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_enc_set_ranges(&enc, NULL, 0), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_enc_end(NULL, buf, sizeof buf, &n), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_enc_end(&enc, buf, sizeof buf, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_fit_ranges(NULL, 1, mask, 1, &ranges, NULL, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_fit_ranges(&f, 1, NULL, 1, &ranges, NULL, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_fit_ranges(&f, 1, mask, 1, NULL, NULL, NULL), PEPFAP_ERR_NULL);
    memset(&dc, 0, sizeof dc);
    assert_int_equal(pepfap_fba_dec_init(NULL, &dc), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_dec_init(&dec, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_dec_feed(NULL, buf, 1, &n), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_dec_poll(NULL, &f, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_dec_finish(NULL), PEPFAP_ERR_NULL);
}

static void other_calls_on_null(void **state)
{
    pepfap_fap_frame_t f;
    uint8_t buf[8];
    (void)state;
    pepfap_fap_clear(NULL);              /* nothing happens */
    pepfap_fap_set(NULL, 3, 1);          /* nothing happens */
    pepfap_fba_config_default(NULL);     /* nothing happens */
    pepfap_fba_enc_request_intra(NULL);  /* nothing happens */
    assert_int_equal(pepfap_fap_is_set(NULL, 3), 0);
    assert_int_equal(pepfap_fap_saturate(NULL), 0);
    assert_int_equal(pepfap_fap_by_name(NULL), 0);
    assert_null(pepfap_fba_dec_stats(NULL));
    assert_int_equal(pepfap_servo_pulse(NULL, 0), 0);
    assert_int_equal(pepfap_pca9685_init_write(0, NULL, 8), 0);
    assert_int_equal(pepfap_pca9685_frame_write(NULL, buf, sizeof buf), 0);
    assert_non_null(pepfap_strerror(PEPFAP_ERR_NULL));
    pepfap_fap_clear(&f);
    assert_int_equal(pepfap_servo_target(NULL, &f, NULL), 0);
}

/* A context in zeroed memory (never initialised) must not produce a stream. */
static void zeroed_encoder_is_refused(void **state)
{
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    uint8_t buf[PEPFAP_FBA_END_BYTES_MAX];
    size_t n = 12345;
    (void)state;
    memset(&enc, 0, sizeof enc);
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, 100);
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, buf, sizeof buf, &n), PEPFAP_ERR_STATE);
    assert_int_equal(pepfap_fba_enc_end(&enc, buf, sizeof buf, &n), PEPFAP_ERR_STATE);
}

/* The same for the decoder: feed used to take 0 bytes with PEPFAP_OK and poll to say NEED_INPUT,
 * so a caller waited forever. */
static void zeroed_decoder_is_refused(void **state)
{
    pepfap_fba_dec_t dec;
    pepfap_fap_frame_t f;
    static const uint8_t bytes[4] = {0x00, 0x00, 0x01, 0xB0};
    size_t n = 12345;
    (void)state;
    memset(&dec, 0, sizeof dec);
    assert_int_equal(pepfap_fba_dec_feed(&dec, bytes, sizeof bytes, &n), PEPFAP_ERR_STATE);
    assert_int_equal(n, 0);
    assert_int_equal(pepfap_fba_dec_poll(&dec, &f, NULL), PEPFAP_ERR_STATE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(err_calls_refuse_null),
        cmocka_unit_test(other_calls_on_null),
        cmocka_unit_test(zeroed_encoder_is_refused),
        cmocka_unit_test(zeroed_decoder_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
