/*
 * api_python_support.c -- small run-time queries that language bindings
 * (the Python package in python/) need on top of the rest of the public
 * API: the case schema version of the linked library, checked on load next
 * to sphsoil_version_number.
 */
#include "sphsoil.h"

int sphsoil_schema_version(void)
{
  return SPHSOIL_SCHEMA_VERSION;
}
