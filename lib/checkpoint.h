/*
 * checkpoint.h -- checkpoints of a simulation (internal; docs/restart.md).
 *
 * A checkpoint holds everything the next step reads: the particle arrays
 * (every entry of particles_fields), the members of the handle listed as
 * saved in lib/checkpoint.c, the stage log, the series so far, the
 * monitors' references, and the case it was made from.  A simulation
 * created from it (sphsoil_sim_create_from_checkpoint) takes every later
 * step bit for bit as the run that wrote it.
 *
 * File: native byte order (the header says which), sections of
 * (name, length, bytes), closed by a section "end" holding an FNV-1a hash
 * of all bytes before it, so that a file cut short or damaged is refused.
 * Written to PATH.tmp, fsync'ed, renamed to PATH and the directory
 * fsync'ed: a crash at any moment leaves the previous checkpoint or the
 * new one, both whole.
 */
#ifndef SPHSOIL_CHECKPOINT_H
#define SPHSOIL_CHECKPOINT_H

#include <stddef.h>

#include "sim_state.h"

typedef struct ckpt_file ckpt_file;

/* Write s to path atomically.  limit > 0 (tests only): stop after about
 * limit bytes of the temporary file and return -2, as a crash in the
 * middle of the write would leave it.  0 or -1 with a message in err. */
int ckpt_write(const sphsoil_sim *s, const char *path, size_t limit, char *err, size_t errlen);

/* Read and check a checkpoint.  0, or -1 with a message in err (a file
 * cut short or damaged says so). */
int ckpt_read(const char *path, ckpt_file **out, char *err, size_t errlen);
void ckpt_free(ckpt_file *f);
/* The effective case JSON and base directory stored in it ("" when none). */
const char *ckpt_case_json(const ckpt_file *f);
const char *ckpt_base_dir(const ckpt_file *f);

/* Overwrite the state of s (created from the same case) with f's.  0 or
 * -1 with a message in err. */
int ckpt_apply(sphsoil_sim *s, const ckpt_file *f, char *err, size_t errlen);

/* Check that the member list of lib/checkpoint.c covers struct sphsoil_sim
 * member by member, and particles_fields struct particles (so that a
 * member added to either but not to the checkpoint is caught).  0, or -1
 * naming the first gap in err. */
int ckpt_layout_check(char *err, size_t errlen);

#endif
