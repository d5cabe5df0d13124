// SPDX-License-Identifier: Zlib
// ServoFace: a nine-servo hobby face on a PCA9685 (I2C address 0x40, SDA = A4, SCL = A5 on an
// Uno), playing the paper's expressions one after the other at 25 frames per second.
// pep_to_fap() turns 12 PEPs into FAPs; pepfap_servo turns FAPs into pulse widths with the limits
// and slew rates of pepfap_servo_hobby_face (const data in flash); the PCA9685 gets one short
// write per channel (the Wire buffer holds 32 bytes).
#include <Wire.h>
#include <pepfap.h>

static pepfap_servo_t servo;
static bool servos_ok;

static bool pca_write(const uint8_t *buf, size_t len)
{
  Wire.beginTransmission((uint8_t)PEPFAP_PCA9685_ADDR);
  Wire.write(buf, len);
  return Wire.endTransmission() == 0;
}

static bool pca_update(void)
{
  for (unsigned c = 0; c < PEPFAP_SERVO_FACE_CHANNELS; c++) {
    uint16_t us = pepfap_servo_pulse(&servo, c);
    uint16_t ticks = pepfap_pca9685_ticks(us);
    uint8_t buf[5] = {(uint8_t)(PEPFAP_PCA9685_LED0_ON_L + 4u * c), 0, 0,
                      (uint8_t)(us ? (ticks & 0xFFu) : 0u),
                      (uint8_t)(us ? (ticks >> 8) : 0x10u)};  // bit 4 of OFF_H: full off
    if (!pca_write(buf, sizeof buf))
      return false;
  }
  return true;
}

void setup()
{
  Serial.begin(115200);
  Wire.begin();
  Wire.setClock(400000);
  servos_ok = pepfap_servo_init(&servo, &pepfap_servo_hobby_face) == PEPFAP_OK;
  for (unsigned i = 0; servos_ok && i < PEPFAP_PCA9685_INIT_WRITES; i++) {
    uint8_t buf[4];
    size_t n = pepfap_pca9685_init_write(i, buf, sizeof buf);
    servos_ok = n > 0 && pca_write(buf, n);
  }
  Serial.println(servos_ok ? F("pepfap ServoFace: PCA9685 ready") : F("pepfap ServoFace: no PCA9685"));
}

void loop()
{
  static unsigned long next_ms;
  static unsigned frame;
  pepfap_pep_frame_t pep;
  pepfap_fap_frame_t fap;
  // 2 s per expression; the intensity ramps up over the first half second.
  unsigned expr = (frame / 50u) % pepfap_expression_count();
  unsigned t = frame % 50u;
  pepfap_q14_t intensity = t >= 12u ? PEPFAP_Q14_ONE : (pepfap_q14_t)(t * (PEPFAP_Q14_ONE / 12));

  if ((long)(millis() - next_ms) < 0)
    return;
  next_ms += 40;  // 25 fps
  frame++;
  if (pepfap_expression_pep((pepfap_expression_id_t)expr, intensity, &pep) < 0 || pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) < 0) {
    (void)pepfap_servo_update(&servo, NULL);  // no valid frame: hold, then relax
  } else {
    (void)pepfap_servo_update(&servo, &fap);
  }
  if (servos_ok)
    servos_ok = pca_update();
}
