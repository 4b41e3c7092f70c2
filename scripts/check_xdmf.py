"""Open a libsphsoil XDMF sidecar in ParaView, headless, and report what it reads.

    pvpython scripts/check_xdmf.py OUT.xmf [--screenshot OUT.png]

With each of ParaView's XDMF readers (the Xdmf2 "XDMFReader", which is what
the GUI calls "XDMF Reader", and the Xdmf3 readers) it lists the time steps
and, at every step, the points, vertex cells and point arrays, the range of
stress_yy and of |velocity|.  The Xdmf3 readers of ParaView 5.11 skip
HyperSlab attributes (they print "Skipping unrecognized array type [None]"),
so for them stress_yy is taken from component 1 of the 4-component "stress".

Exits non-zero if a reader fails, a step has no points or no cells, the time
steps differ from the file's <Time> values, or the readers disagree.  Needs
only pvpython (Debian: python3-paraview); nothing is rendered and no display
is needed, except for --screenshot, which draws the last step's particles
coloured by stress_yy and needs an X display (Debian's ParaView cannot
render offscreen):
`xvfb-run -a -s "-screen 0 1024x768x24" pvpython scripts/check_xdmf.py ...`
(a 24-bit screen: GLX fails on xvfb-run's default 8-bit one).
`make test-paraview` runs it on two short runs (CI does); `make check` does not
depend on ParaView.
"""
import re
import sys

from paraview import servermanager
from paraview.simple import Delete, GetParaViewVersion, XDMFReader

try:
    from paraview.simple import Xdmf3ReaderS, Xdmf3ReaderT
except ImportError:  # built without the Xdmf3 readers
    Xdmf3ReaderS = Xdmf3ReaderT = None


def xmf_times(path):
    with open(path) as f:
        return [float(v) for v in re.findall(r'<Time Value="([^"]+)"', f.read())]


def read_all(reader_name, make, path, want_times):
    """Return ({time: (npoints, ncells, stress_yy range, |v| range)}, ok)."""
    print(f"== {reader_name}")
    src = make(path)
    tv = src.TimestepValues
    times = [tv] if isinstance(tv, float) else list(tv or [])
    print(f"   time steps: {times}")
    ok = True
    if len(times) != len(want_times) or any(
        abs(a - b) > 1e-12 * max(1.0, abs(b)) for a, b in zip(times, want_times)
    ):
        print(f"   FAIL: the file says {want_times}")
        ok = False
    out = {}
    arrays = {}
    for t in times:
        # The proxy's own method: paraview.simple.UpdatePipeline takes
        # time=0.0 for "no time given".
        src.UpdatePipeline(t)
        data = servermanager.Fetch(src)
        if data.IsA("vtkMultiBlockDataSet"):
            data = data.GetBlock(0)
        npts, ncells = data.GetNumberOfPoints(), data.GetNumberOfCells()
        pd = data.GetPointData()
        arrays = {
            pd.GetArrayName(i): pd.GetArray(i).GetNumberOfComponents()
            for i in range(pd.GetNumberOfArrays())
        }
        if "stress_yy" in arrays:
            syy, how = pd.GetArray("stress_yy").GetRange(0), "stress_yy"
        elif "stress" in arrays:
            syy, how = pd.GetArray("stress").GetRange(1), "stress[1]"
        else:
            syy, how = None, "-"
            ok = False
        v = pd.GetArray("velocity")
        vrange = v.GetRange(-1) if v else None
        ncomp = v.GetNumberOfComponents() if v else 0
        print(f"   t = {t:.6g}: {npts} points, {ncells} cells, {how} range {syy}, "
              f"|velocity| ({ncomp} components) range {vrange}")
        if npts == 0 or ncells == 0:
            print("   FAIL: no points or no cells (ParaView would draw nothing)")
            ok = False
        out[t] = (npts, ncells, syy, vrange)
    print(f"   arrays: {arrays}")
    Delete(src)
    return out, ok


def screenshot(path, png):
    from paraview.simple import ColorBy, CreateView, Render, ResetCamera, SaveScreenshot, Show

    src = XDMFReader(FileNames=[path])
    view = CreateView("RenderView")
    view.ViewSize = [800, 600]
    view.ViewTime = src.TimestepValues[-1]
    rep = Show(src, view)
    rep.SetRepresentationType("Points")
    rep.PointSize = 6
    ColorBy(rep, ("POINTS", "stress_yy"))
    rep.RescaleTransferFunctionToDataRange(False, True)
    rep.SetScalarBarVisibility(view, True)
    ResetCamera(view)
    Render(view)
    SaveScreenshot(png, view)
    print(f"screenshot of t = {view.ViewTime:.6g}: {png}")
    # Tear down before the interpreter does: left to exit, the render window
    # dies after its X connection (GLXBadContext under Xvfb).
    Delete(rep)
    Delete(view)
    Delete(src)


def main():
    args = sys.argv[1:]
    png = None
    if len(args) == 3 and args[1] == "--screenshot":
        png = args[2]
        args = args[:1]
    if len(args) != 1:
        print(__doc__)
        return 2
    path = args[0]
    print(f"ParaView {GetParaViewVersion()}, {path}")
    want = xmf_times(path)
    readers = [("XDMFReader (Xdmf2)", lambda p: XDMFReader(FileNames=[p]))]
    if Xdmf3ReaderS is not None:
        readers.append(("Xdmf3ReaderS", lambda p: Xdmf3ReaderS(FileName=[p])))
        readers.append(("Xdmf3ReaderT", lambda p: Xdmf3ReaderT(FileName=[p])))
    results, ok = [], True
    for name, make in readers:
        res, good = read_all(name, make, path, want)
        results.append(res)
        ok = ok and good
    for res in results[1:]:
        if res != results[0]:
            print("FAIL: the readers disagree")
            ok = False
    if png and ok:
        screenshot(path, png)
    print("OK" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
