// libFuzzer target: a control request's parameters as the server takes them. The first byte
// chooses the request (set_camera, set_params, set_transfer_function); the rest is its JSON. Parsed,
// applied to a frame's state and made into a request for a small volume, then validated. Errors
// must be ParameterError or std::invalid_argument (what the server turns into an error reply).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string_view>

#include "tilecast/tilecast.hpp"

using namespace tilecast;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Scene scene = Scene::single(std::make_shared<const Volume>(makeSheppLogan(8)));
  if (size < 1) return 0;
  const ParameterRequest kinds[] = {ParameterRequest::Camera, ParameterRequest::Params,
                                    ParameterRequest::TransferFunction};
  const ParameterRequest kind = kinds[data[0] % 3];
  const std::string_view body(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    const ParameterSet given = ParameterSet::fromJson(body, kind);
    FrameParameters state;
    applyParameters(given, state);
    const FrameRequest request = makeFrameRequest(state, scene);
    validateRequest(request);
    (void)resolveSettings(request.settings, request.scene, request.size);
  } catch (const std::invalid_argument&) {  // ParameterError, TransferFunctionError's kin
  } catch (const TransferFunctionError&) {
  }
  return 0;
}
