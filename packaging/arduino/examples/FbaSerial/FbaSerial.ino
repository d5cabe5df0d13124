// SPDX-License-Identifier: Zlib
// FbaSerial: the paper's expressions as an MPEG-4 FBA stream on Serial (115200 8N1), 25 frames
// per second, intra-only profile with a CRC-16 per frame (no model RAM: fits an Uno). On the host:
//   pepfap listen /dev/ttyACM0 -o face.fap      (or: pepfap view /dev/ttyACM0)
#include <pepfap.h>

static pepfap_fba_enc_t enc;
static uint8_t buf[PEPFAP_FBA_FRAME_BYTES_MAX];
static bool enc_ok;

void setup()
{
  pepfap_fba_config_t cfg;
  Serial.begin(115200);
  pepfap_fba_config_default(&cfg);         // 25 fps, fap_quant 1, plane start codes
  cfg.profile = PEPFAP_FBA_INTRA_ONLY;     // no model RAM
  cfg.flags |= PEPFAP_FBA_INTEGRITY;       // CRC-16 per frame for the UART link
  enc_ok = pepfap_fba_enc_init(&enc, &cfg, NULL, 0) >= 0;
}

void loop()
{
  static unsigned long next_ms;
  static unsigned frame;
  pepfap_pep_frame_t pep;
  pepfap_fap_frame_t fap;
  size_t len;
  unsigned expr = (frame / 50u) % pepfap_expression_count();

  if (!enc_ok || (long)(millis() - next_ms) < 0)
    return;
  next_ms += 40;
  frame++;
  if (pepfap_expression_pep((pepfap_expression_id_t)expr, PEPFAP_Q14_ONE, &pep) < 0 || pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) < 0)
    return;
  if (pepfap_fba_enc_frame(&enc, &fap, buf, sizeof buf, &len) >= 0)
    Serial.write(buf, len);
}
