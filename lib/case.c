/*
 * case.c -- JSON cases: the handle, the validation run and what a case
 * answers (include/sphsoil.h, sphsoil_case_*).
 *
 * Validation runs in three passes, each collecting every error it finds:
 *  1. the schema walk (lib/case_validate.c): unknown and duplicate keys,
 *     types, ranges, missing required keys, keys not allowed by a sibling's
 *     value; it builds the effective document (validated values plus
 *     defaults, in table order);
 *  2. compilation of the effective document into a cfg_case
 *     (lib/case_compile.c) with the rules that involve several keys (unique
 *     names, references, psi <= phi, c_r <= c, simple polygons, increasing
 *     record times, ...);
 *  3. geometry and time step: empty bodies, overlapping bodies, the
 *     periodic domain and the stable time step, for the parts of the case
 *     that passed 1 and 2.
 * Parsing is lib/case_parse.c, the path setters lib/case_set.c, the
 * summary lib/case_summary.c; lib/case_int.h says what they share.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "case.h"
#include "case_int.h"
#include "schema.h"

sphsoil_status case_run_validation(sphsoil_case *c)
{
  case_vctx v;
  cJSON *eff;
  cfg_case *cfg = NULL;
  size_t count = 0;
  const cJSON *doc = c->doc;

  case_clear_results(c);
  memset(&v, 0, sizeof v);
  v.c = c;
  v.base_dir = c->base_dir;
  eff = cJSON_CreateObject();
  if (!eff)
    return SPHSOIL_ERR_NOMEM;
  v.stack[0] = eff;
  case_walk(&v, doc, eff, "");
  if (cJSON_IsString(cJSON_GetObjectItemCaseSensitive(eff, "name")))
    case_copy_name(c->name, cJSON_GetObjectItemCaseSensitive(eff, "name")->valuestring);
  if (!v.nomem)
    cfg = case_compile(&v, eff, &count);
  if (!v.nomem && c->nerrors == 0) {
    char *text = cJSON_Print(eff);
    if (!text || !(cfg->effective_json = case_strdup(text)) ||
        (c->base_dir && !(cfg->base_dir = case_strdup(c->base_dir))))
      v.nomem = 1;
    cJSON_free(text);
  }
  cJSON_Delete(eff);
  if (v.nomem) {
    cfg_free(cfg);
    case_clear_results(c);
    return SPHSOIL_ERR_NOMEM;
  }
  if (c->nerrors > 0) {
    cfg_free(cfg);
    return case_build_errmsg(c) == 0 ? SPHSOIL_ERR_CASE : SPHSOIL_ERR_NOMEM;
  }
  c->cfg = cfg;
  c->nparticles = count;
  {
    double dt = case_estimate_dt(cfg);
    c->est_steps = dt > 0.0 ? ceil(cfg_end_time(cfg) / dt) : 0.0;
  }
  c->summary = case_summary_text(cfg, count, c->est_steps);
  if (!c->summary || case_build_errmsg(c) != 0) {
    case_clear_results(c);
    return SPHSOIL_ERR_NOMEM;
  }
  c->valid = 1;
  return SPHSOIL_OK;
}

void sphsoil_case_destroy(sphsoil_case *c)
{
  if (!c)
    return;
  case_clear_results(c);
  cJSON_Delete(c->doc);
  free(c->base_dir);
  free(c);
}

sphsoil_status sphsoil_case_validate(sphsoil_case *c)
{
  if (!c)
    return SPHSOIL_ERR_ARG;
  if (!c->doc)
    return SPHSOIL_ERR_CASE; /* the text did not parse: its error stays */
  return case_run_validation(c);
}

int sphsoil_case_is_valid(const sphsoil_case *c)
{
  return c && c->valid;
}

size_t sphsoil_case_error_count(const sphsoil_case *c)
{
  return c ? c->nerrors : 0;
}

sphsoil_status sphsoil_case_error(const sphsoil_case *c, size_t i, const char **path,
                                  const char **message)
{
  if (!c)
    return SPHSOIL_ERR_ARG;
  if (i >= c->nerrors)
    return SPHSOIL_ERR_RANGE;
  if (path)
    *path = c->err_path[i];
  if (message)
    *message = c->err_msg[i];
  return SPHSOIL_OK;
}

const char *sphsoil_case_errmsg(const sphsoil_case *c)
{
  return c && c->errmsg_all ? c->errmsg_all : "";
}

const char *sphsoil_case_effective_json(const sphsoil_case *c)
{
  return c && c->valid && c->cfg && c->cfg->effective_json ? c->cfg->effective_json : "";
}

const char *sphsoil_case_summary(const sphsoil_case *c)
{
  if (!c)
    return "";
  if (c->valid && c->summary)
    return c->summary;
  return c->errmsg_all ? c->errmsg_all : "";
}

const char *sphsoil_case_name(const sphsoil_case *c)
{
  return c ? c->name : "";
}

size_t sphsoil_case_particle_count(const sphsoil_case *c)
{
  return c && c->valid ? c->nparticles : 0;
}

double sphsoil_case_estimated_steps(const sphsoil_case *c)
{
  return c && c->valid ? c->est_steps : 0.0;
}

double sphsoil_case_end_time(const sphsoil_case *c)
{
  return c && c->valid ? cfg_end_time(c->cfg) : 0.0;
}

int sphsoil_case_search_stage(const sphsoil_case *c)
{
  if (!c || !c->valid)
    return -1;
  for (size_t i = 0; i < c->cfg->nstages; i++)
    if (c->cfg->stages[i].search)
      return (int)i;
  return -1;
}

const char *sphsoil_case_reference_markdown(void)
{
  return schema_markdown();
}

const cfg_case *case_config(const sphsoil_case *c)
{
  return c && c->valid ? c->cfg : NULL;
}

const char *case_base_dir(const sphsoil_case *c)
{
  return c ? c->base_dir : NULL;
}
