"""What the peer benchmark matches between Tilecast and VTK, and what it cannot, as printed in
peers.md (bench/peers/README.md explains each point)."""


def yes(flag):
    return "yes" if flag else "NO"


def matched(lighting, light_option, lights, threads, ert_alpha):
    a, d, s, p = lighting
    source = ("`tilecast render --light` and VTK's vtkVolumeProperty defaults" if light_option
              else "Tilecast's fixed Blinn–Phong, the VTK property set to match")
    return [
        f"Lighting: ambient {a}, diffuse {d}, specular {s}, shininess {p} ({source}).",
        f"VTK's light is a headlight: {yes(lights['headlight'])}; it follows the camera: "
        f"{yes(lights['follows_camera'])}; two-sided lighting: {yes(lights['two_sided'])}. Its ambient colour is "
        "white: vtkLight's default black one would cancel the ambient term. Tilecast: a two-sided headlight.",
        f"{threads} threads: vtkMultiThreader.SetGlobalMaximumNumberOfThreads({threads}) and the fixed-point "
        f"mapper's SetNumberOfThreads; `tilecast render --threads {threads}`.",
        "Step: VTK at one voxel, the smallest spacing (SetSampleDistance; the fixed-point mapper's default 1.0 "
        "on unit spacing), AutoAdjustSampleDistances off, ImageSampleDistance 1; Tilecast at its defaults "
        "(the step and early termination its --quality 45 chooses, in the table). The CT head also with "
        "Tilecast at one voxel (`--step`), the same step as VTK.",
        "Trilinear interpolation, classified after interpolating; the same piecewise-linear colour and opacity "
        "points; opacity per unitLengthMm = ScalarOpacityUnitDistance, corrected for the step by both.",
        f"Early termination: at one voxel Tilecast `--ert {ert_alpha:.5f}`, where VTK's fixed-point caster "
        "stops (transmission below 255/32767); at its defaults, what its quality target chooses.",
        "Camera: set up in VTK (ResetCamera, Azimuth, Elevation, Zoom), passed to Tilecast as --eye/--look-at/"
        "--up/--fov from its Position, FocalPoint, ViewUp and ViewAngle; VTK reads the same file (same origin, "
        "spacing, values: checked against `tilecast info`).",
        "Time: VTK around renderWindow.Render() only (including drawing its image into the off-screen window), "
        "after two warm-up renders; Tilecast's `--stats` render_ms (request to last tile, no file loading), "
        "after two warm-up frames in the same process (`--repeat 1`).",
    ]


def not_matched():
    return [
        "VTK-Smart's step: the smart mapper locks its ray caster to half the *mean* spacing "
        "(LockSampleDistanceToInputSpacing, not reachable from Python); smart_step_mm in the CSV.",
        "Shading: VTK takes one gradient per voxel, quantises its direction to 2 bytes, shades each voxel and "
        "interpolates the 8 shaded intensities; Tilecast interpolates the gradient and shades each sample. "
        "A zero gradient gets ambient light only in VTK, full diffuse in Tilecast.",
        "Light direction: one for the whole image in VTK (the view direction); Tilecast's follows each ray "
        "(about 16° off at the corners).",
        "Geometry: VTK's volume ends at the outer voxel centres, Tilecast's half a voxel beyond; VTK samples "
        "from the entry point, Tilecast at segment midpoints.",
        "Arithmetic: VTK rounds the interpolated value to a whole number for its tables and composites in "
        "15-bit fixed point; Tilecast works in float with a 4096-entry table.",
    ]
