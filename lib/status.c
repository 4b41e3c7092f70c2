/*
 * status.c -- status strings and version.
 */
#include "sphsoil.h"

const char *sphsoil_status_string(sphsoil_status status)
{
  switch (status) {
  case SPHSOIL_OK: return "ok";
  case SPHSOIL_ERR_NOMEM: return "out of memory";
  case SPHSOIL_ERR_ARG: return "invalid argument";
  case SPHSOIL_ERR_CASE: return "invalid case";
  case SPHSOIL_ERR_IO: return "input/output error";
  case SPHSOIL_ERR_HDF5: return "HDF5 error";
  case SPHSOIL_ERR_UNSTABLE: return "the run became unstable";
  case SPHSOIL_STOPPED: return "stopped on request";
  case SPHSOIL_ERR_STATE: return "call not valid in this state";
  case SPHSOIL_ERR_RANGE: return "index or size out of range";
  case SPHSOIL_ERR_NOTFOUND: return "not found";
  case SPHSOIL_ERR_MATERIAL: return "constitutive update failed";
  case SPHSOIL_ERR_INTERNAL: return "internal error";
  case SPHSOIL_ERR_CUT_SHORT: return "result file cut short";
  }
  return "unknown status";
}

int sphsoil_version_number(void)
{
  return SPHSOIL_VERSION_NUMBER;
}

const char *sphsoil_version_string(void)
{
  return SPHSOIL_VERSION_STRING;
}
