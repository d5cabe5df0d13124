/*
 * pepfap — streaming MPEG-4 FBA FAP decoder, allocation-free. Include pepfap.h, not this.
 * DRAFT CONTRACT: owned by the decoder module; filled in there.
 */
#ifndef PEPFAP_FBADEC_H
#define PEPFAP_FBADEC_H

#include "pepfap.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef __cplusplus
}
#endif

#endif /* PEPFAP_FBADEC_H */
