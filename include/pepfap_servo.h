/*
 * pepfap — FAP frames to servo pulse widths, with limits, slew-rate limits and a relax state.
 * Allocation-free. Include pepfap.h, not this.
 *
 * DRAFT CONTRACT: owned by the servo module; filled in there.
 */
#ifndef PEPFAP_SERVO_H
#define PEPFAP_SERVO_H

#include "pepfap.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef __cplusplus
}
#endif

#endif /* PEPFAP_SERVO_H */
