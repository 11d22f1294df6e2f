// The push model's parameters (models/push_params.hpp, config/push_params.yaml): any text either
// parses or is refused with a ParamsError; what parses must survive FormatPushParams.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"

#include "foresight/models/push_params.hpp"

namespace foresight::fuzz {

int FuzzPushParamsYaml(const std::uint8_t* data, std::size_t size) {
  models::PushParams params;
  try {
    params = models::ParsePushParams(std::string(AsText(data, size)), "push_params.yaml");
  } catch (const models::ParamsError&) {
    return 0;  // refused with the documented error
  }
  // The program's own output of parsed parameters must read back (6 digits: values need not match).
  try {
    models::ParsePushParams(models::FormatPushParams(params, "fuzz"), "formatted.yaml");
  } catch (const models::ParamsError& e) {
    Finding(std::string("push_params.yaml: Format(p) is refused: ") + e.what());
  }
  return 0;
}

}  // namespace foresight::fuzz
