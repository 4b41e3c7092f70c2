/*
 * point_json.c -- sphsoil_point_create: a material point from a material
 * object in case syntax.  Kept apart from lib/point.c so that the driver
 * (and its tests) link without the JSON case parser (lib/case_parse.c).
 */
#include <stdio.h>

#include "case.h"
#include "point.h"

sphsoil_status sphsoil_point_create(const char *material_json, sphsoil_point **out, char *errbuf,
                                    size_t errbuf_size)
{
  cfg_material m;
  char err[1024];
  int st;

  if (errbuf && errbuf_size > 0)
    errbuf[0] = '\0';
  if (!out)
    return SPHSOIL_ERR_ARG;
  *out = NULL;
  if (!material_json) {
    if (errbuf && errbuf_size > 0)
      snprintf(errbuf, errbuf_size, "sphsoil_point_create: material_json is NULL");
    return SPHSOIL_ERR_ARG;
  }
  err[0] = '\0';
  if (case_material_from_json(material_json, &m, err, sizeof err) != 0) {
    if (errbuf && errbuf_size > 0)
      snprintf(errbuf, errbuf_size, "%s", err[0] ? err : "invalid material");
    return SPHSOIL_ERR_CASE;
  }
  st = point_create_from_cfg(&m, out);
  cfg_material_clear(&m);
  if (st != SPHSOIL_OK && errbuf && errbuf_size > 0)
    snprintf(errbuf, errbuf_size, "sphsoil_point_create: %s",
             st == SPHSOIL_ERR_NOMEM ? "out of memory" : "material parameters out of range");
  return (sphsoil_status)st;
}
