// libFuzzer target: the transfer-function JSON format (README), parsed for a data range and its
// classification table built, as a frame would. Bad input must be a TransferFunctionError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "tilecast/transfer_function.hpp"

using namespace tilecast;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const TransferFunction tf = parseTransferFunction(text, {-1000, 3000}, "fuzz.json");
    for (double v : {-2000.0, -1000.0, 0.0, 500.0, 3000.0, 1e30}) {
      (void)tf.colour(v);
      (void)tf.alpha(v);
      (void)tf.sigmaPerMm(v);
    }
  } catch (const TransferFunctionError&) {
  }
  return 0;
}
