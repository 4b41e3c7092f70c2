/*
 * xdmf.h -- the XDMF sidecar of a result file (internal): an XML file
 * beside OUT.h5 that lets ParaView open the frames as particles with
 * fields (docs/design.md section 5).  Written from the HDF5 file itself,
 * so it can be regenerated for any result.
 */
#ifndef SPHSOIL_XDMF_H
#define SPHSOIL_XDMF_H

#include <stddef.h>

/* The sidecar path for an HDF5 path: .h5 replaced by .xmf, or .xmf
 * appended (caller frees; NULL when out of memory). */
char *xdmf_path(const char *h5path);

/* Write the sidecar of an existing result file from the frames it holds
 * (h5out_close does this).  A file without frames gets no sidecar
 * (ParaView cannot open an empty one) and a stale one is removed.
 * 0, or -1 with a message in err. */
int xdmf_write(const char *h5path, char *err, size_t errlen);

#endif
