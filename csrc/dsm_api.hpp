// The C API with its include guard and types: include this, never dsm_api.h directly.
#ifndef TINYDSM_DSM_API_HPP
#define TINYDSM_DSM_API_HPP

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#include "dsm_api.h"

#ifdef __cplusplus
}
#endif

#endif
