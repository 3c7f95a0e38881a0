"""Opens a run's fields.xdmf in ParaView, the deformed grid coloured by the density ratio
rho/rho0 (the cell field density_ratio), and saves a picture of every time in the series.

    pvpython examples/paraview/density.py out/tether-pair               # tether-pair.density.png
    pvpython examples/paraview/density.py out/cycle-pair --every-time   # cycle-pair.density.NNNN.png

Without a display (a server, CI): ``xvfb-run pvpython ...``, or ``pvbatch`` where ParaView was
built for offscreen rendering. In the ParaView window the same steps are: File > Open
fields.xdmf (the "XDMF Reader"), then Extract Block "deformed", colour by density_ratio, and the
time slider runs over the load steps (and the adaptive cycles after them). Tried with Debian 12's
ParaView 5.11 (packages paraview, python3-paraview, xvfb).
"""

import argparse
import os

from paraview import simple as pv


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", help="a run's output directory (it holds fields.xdmf)")
    parser.add_argument("--out", help="the picture (default NAME.density.png here, NAME the run "
                        "directory's: a run's directory holds only what the run wrote)")
    parser.add_argument("--every-time", action="store_true", help="one picture per time")
    parser.add_argument("--range", nargs=2, type=float, metavar=("MIN", "MAX"),
                        help="the colour range of rho/rho0 (default: the data's)")
    a = parser.parse_args()

    xdmf = os.path.join(a.run_dir, "fields.xdmf")
    if not os.path.isfile(xdmf):
        parser.error(f"{xdmf}: no such file (is {a.run_dir} a run's directory?)")
    reader = pv.XDMFReader(registrationName="fields.xdmf", FileNames=[xdmf])
    reader.UpdatePipelineInformation()
    # Two grids over the same cells: "reference" (geometry /mesh/nodes) and "deformed". The
    # reader lists a time series' states as "deformed", "deformed[1]", ...: all of them.
    reader.GridStatus = [g for g in reader.GridStatus.Available if g.split("[")[0] == "deformed"]
    reader.CellArrayStatus = ["density_ratio", "det_F", "lambda1", "lambda2", "phase",
                              "lambda2_direction"]
    times = list(reader.TimestepValues or [])

    view = pv.CreateView("RenderView")
    view.ViewSize = [1200, 900]
    view.OrientationAxesVisibility = 0
    view.InteractionMode = "2D"
    shown = pv.Show(reader, view)
    pv.ColorBy(shown, ("CELLS", "density_ratio"))
    lut = pv.GetColorTransferFunction("density_ratio")
    lut.ApplyPreset("Viridis (matplotlib)", True)
    shown.SetScalarBarVisibility(view, True)
    bar = pv.GetScalarBar(lut, view)
    bar.Title = "rho/rho0"
    bar.ComponentTitle = ""
    bar.RangeLabelFormat = "%-#6.3g"

    def picture(path, time=None):
        if time is not None:
            view.ViewTime = time
        reader.UpdatePipeline(time if time is not None else 0.0)
        if a.range:
            lut.RescaleTransferFunction(*a.range)
        else:
            shown.RescaleTransferFunctionToDataRange(False, True)
        view.ResetCamera()
        pv.SaveScreenshot(path, view, ImageResolution=[1200, 900])
        print(path)

    name = os.path.basename(os.path.normpath(a.run_dir))
    stem = a.out or f"{name}.density.png"
    if a.every_time and times:
        root, ext = os.path.splitext(stem)
        for k, t in enumerate(times):
            picture(f"{root}.{k:04d}{ext}", t)
    else:
        picture(stem, times[-1] if times else None)


if __name__ == "__main__":
    main()
