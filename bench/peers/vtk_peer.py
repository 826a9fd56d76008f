"""VTK's side of the peer benchmark: vtkFixedPointVolumeRayCastMapper and vtkSmartVolumeMapper
(forced to ray casting, which runs a vtkFixedPointVolumeRayCastMapper inside), each in its own
off-screen window of the benchmark's image size."""
import time

import numpy as np
import vtk
from vtk.util import numpy_support
from vtkmodules.vtkParallelCore import vtkDummyController, vtkMultiProcessController

# Debian builds VTK with MPI, so vtkNrrdReader is vtkPNrrdReader, which fails ("No MPI Controller
# available") without a global controller. A dummy one makes it read the detached, big-endian and
# gzip headers of the data sets; the values were checked equal to numpy's reading of the payloads.
_CONTROLLER = vtkDummyController()
vtkMultiProcessController.SetGlobalController(_CONTROLLER)

MAPPERS = ("vtk-fp", "vtk-smart")


def read_volume(path):
    reader = vtk.vtkNrrdReader()
    reader.SetFileName(path)
    reader.Update()
    image = vtk.vtkImageData()
    image.DeepCopy(reader.GetOutput())
    return image


def smart_step_mm(image):
    """The step vtkSmartVolumeMapper's ray caster really takes: it locks it to the input spacing
    (LockSampleDistanceToInputSpacing, not reachable from Python), vtkVolumeMapper::
    SpacingAdjustedSampleDistance: half the mean spacing, less for volumes under 100 voxels a side."""
    spacing, extent = image.GetSpacing(), image.GetExtent()
    step = sum(spacing) / 6
    voxels = ((extent[1] - extent[0]) * (extent[3] - extent[2]) * (extent[5] - extent[4])) ** 0.333
    return step * (0.01 + 0.99 * voxels / 100) if voxels < 100 else step


def make_mapper(kind, threads):
    if kind == "vtk-fp":
        mapper = vtk.vtkFixedPointVolumeRayCastMapper()
        mapper.SetNumberOfThreads(threads)
        mapper.LockSampleDistanceToInputSpacingOff()
    else:
        mapper = vtk.vtkSmartVolumeMapper()
        mapper.SetRequestedRenderModeToRayCast()
        mapper.InteractiveAdjustSampleDistancesOff()
    mapper.AutoAdjustSampleDistancesOff()
    return mapper


def volume_property(tf, shade, lighting):
    colour, opacity = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
    colour.SetColorSpaceToRGB()
    for value, r, g, b in tf.colour:
        colour.AddRGBPoint(value, r, g, b)
    for value, alpha in tf.opacity:
        opacity.AddPoint(value, alpha)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(tf.unit_mm)
    prop.SetInterpolationTypeToLinear()
    prop.SetShade(1 if shade else 0)
    ambient, diffuse, specular, power = lighting
    prop.SetAmbient(ambient)
    prop.SetDiffuse(diffuse)
    prop.SetSpecular(specular)
    prop.SetSpecularPower(power)
    return prop


def headlight():
    """The light VTK's renderer would make by itself (a white headlight of intensity 1), but with a
    white ambient colour: vtkLight's default ambient colour is black, which makes the volume
    property's ambient coefficient do nothing (the encoded-gradient shader multiplies the two)."""
    light = vtk.vtkLight()
    light.SetLightTypeToHeadlight()
    light.SetAmbientColor(1, 1, 1)
    return light


class VtkView:
    """One mapper in one off-screen window: a black background and the default headlight."""

    def __init__(self, kind, image, threads):
        self.kind = kind
        self.mapper = make_mapper(kind, threads)
        self.mapper.SetInputData(image)
        self.volume = vtk.vtkVolume()
        self.volume.SetMapper(self.mapper)
        self.renderer = vtk.vtkRenderer()
        self.renderer.SetBackground(0, 0, 0)
        self.renderer.AddLight(headlight())
        self.renderer.AddVolume(self.volume)
        self.window = vtk.vtkRenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetAlphaBitPlanes(1)
        self.window.SetMultiSamples(0)
        self.window.AddRenderer(self.renderer)

    def configure(self, scene, prop, step_mm):
        self.volume.SetProperty(prop)
        self.mapper.SetSampleDistance(step_mm)
        if self.kind == "vtk-fp":
            self.mapper.SetImageSampleDistance(1.0)
        self.window.SetSize(*scene.size)
        self.set_camera(scene)

    def set_camera(self, scene):
        """The VTK way: the front view (the volume's row 0 faces the camera, slice 0 at the top, as
        Tilecast shows an image stack), ResetCamera, Azimuth, Elevation, Zoom."""
        camera = self.renderer.GetActiveCamera()
        centre = self.volume.GetCenter()
        camera.SetFocalPoint(*centre)
        camera.SetPosition(centre[0], centre[1] - 1, centre[2])
        camera.SetViewUp(0, 0, -1)
        camera.SetViewAngle(30)
        self.renderer.ResetCamera()
        camera.Azimuth(scene.azimuth)
        camera.Elevation(scene.elevation)
        camera.OrthogonalizeViewUp()
        camera.Zoom(scene.zoom)
        self.renderer.ResetCameraClippingRange()

    def camera(self):
        """(eye, look-at, up, vertical field of view in degrees) after set_camera."""
        c = self.renderer.GetActiveCamera()
        return c.GetPosition(), c.GetFocalPoint(), c.GetViewUp(), c.GetViewAngle()

    def lights(self):
        ren = self.renderer
        light = ren.GetLights().GetItemAsObject(0)
        return {"headlight": bool(light.LightTypeIsHeadlight()), "follows_camera": bool(ren.GetLightFollowCamera()),
                "two_sided": bool(ren.GetTwoSidedLighting()), "count": ren.GetLights().GetNumberOfItems()}

    def render_ms(self):
        start = time.perf_counter()
        self.window.Render()
        return (time.perf_counter() - start) * 1000

    def image(self):
        """The framebuffer as float RGBA in 0..1, row 0 at the top."""
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(self.window)
        grab.SetInputBufferTypeToRGBA()
        grab.ReadFrontBufferOff()
        grab.Update()
        width, height, _ = grab.GetOutput().GetDimensions()
        pixels = numpy_support.vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())
        return pixels.reshape(height, width, 4)[::-1].astype(np.float64) / 255

    def close(self):
        self.window.Finalize()
