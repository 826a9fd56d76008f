/// @file
/// Every public header of the engine library in one include. engine_tbb.hpp alone is left out:
/// it is the one that needs oneTBB's headers (include it, and link tilecast::engine_tbb, to run
/// frames in a service's own arena).
#pragma once

#include "tilecast/camera.hpp"
#include "tilecast/dvh.hpp"
#include "tilecast/engine.hpp"
#include "tilecast/frame.hpp"
#include "tilecast/frame_parameters.hpp"
#include "tilecast/frame_of_reference.hpp"
#include "tilecast/geometry.hpp"
#include "tilecast/histogram.hpp"
#include "tilecast/image.hpp"
#include "tilecast/image_assembler.hpp"
#include "tilecast/image_metrics.hpp"
#include "tilecast/parameters.hpp"
#include "tilecast/phantom.hpp"
#include "tilecast/quality.hpp"
#include "tilecast/rasterize.hpp"
#include "tilecast/reference_render.hpp"
#include "tilecast/refinement.hpp"
#include "tilecast/render.hpp"
#include "tilecast/render_settings.hpp"
#include "tilecast/rt_struct.hpp"
#include "tilecast/scene.hpp"
#include "tilecast/schedule_sim.hpp"
#include "tilecast/tile_sink.hpp"
#include "tilecast/trace.hpp"
#include "tilecast/transfer_function.hpp"
#include "tilecast/version.hpp"
#include "tilecast/volume.hpp"
#include "tilecast/volume_io.hpp"
