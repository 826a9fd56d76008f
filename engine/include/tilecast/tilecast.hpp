// Everything public in one include.
#pragma once

#include "tilecast/camera.hpp"
#include "tilecast/dicom.hpp"
#include "tilecast/dvh.hpp"
#include "tilecast/geometry.hpp"
#include "tilecast/image.hpp"
#include "tilecast/image_metrics.hpp"
#include "tilecast/phantom.hpp"
#include "tilecast/renderer.hpp"
#include "tilecast/transfer_function.hpp"
#include "tilecast/volume.hpp"
#include "tilecast/volume_io.hpp"
