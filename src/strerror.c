/* SPDX-License-Identifier: Zlib */
/* Texts for pepfap_err_t. */
#include "pepfap.h"

const char *pepfap_strerror(pepfap_err_t err)
{
    switch (err) {
    case PEPFAP_OK: return "ok";
    case PEPFAP_CLAMPED: return "input clamped to its range";
    case PEPFAP_FRAME: return "frame decoded";
    case PEPFAP_NEED_INPUT: return "more input needed";
    case PEPFAP_END: return "end of stream";
    case PEPFAP_ERR_NULL: return "null pointer argument";
    case PEPFAP_ERR_ARG: return "invalid argument";
    case PEPFAP_ERR_NOT_FOUND: return "no such name";
    case PEPFAP_ERR_BUF_SMALL: return "buffer or memory too small";
    case PEPFAP_ERR_STATE: return "call out of sequence";
    case PEPFAP_ERR_OVERFLOW: return "decoder input buffer full";
    case PEPFAP_ERR_SYNTAX: return "bitstream syntax error";
    case PEPFAP_ERR_MARKER: return "bitstream marker bit is 0";
    case PEPFAP_ERR_STUFFING: return "bitstream stuffing bit is 0";
    case PEPFAP_ERR_SYMBOL: return "arithmetic symbol outside the model";
    case PEPFAP_ERR_TRUNCATED: return "frame truncated";
    case PEPFAP_ERR_NO_INTRA: return "inter frame before any intra frame";
    case PEPFAP_ERR_UNSUPPORTED: return "unsupported bitstream feature";
    case PEPFAP_ERR_INTEGRITY: return "frame integrity check failed";
    case PEPFAP_ERR_VALUE: return "value outside the coded range";
    }
    return "unknown error";
}
