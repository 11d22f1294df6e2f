// Scene files (sim_hil/scenario.hpp): any text either parses or is refused with a ScenarioError;
// what parses must survive FormatScenario and parse back to the same objects.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"

#include "foresight/sim_hil/scenario.hpp"

namespace foresight::fuzz {
namespace {

bool SameObjects(const sim_hil::Scenario& a, const sim_hil::Scenario& b) {
  if (a.objects.size() != b.objects.size()) return false;
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    const sim_hil::SceneObject& x = a.objects[i];
    const sim_hil::SceneObject& y = b.objects[i];
    if (x.shape != y.shape || x.rgb != y.rgb || x.p_W != y.p_W || x.rpy_rad != y.rpy_rad) return false;
  }
  return true;
}

}  // namespace

int FuzzScene(const std::uint8_t* data, std::size_t size) {
  sim_hil::Scenario scene;
  try {
    scene = sim_hil::ParseScenario(AsText(data, size), "fuzz.txt");
  } catch (const sim_hil::ScenarioError&) {
    return 0;  // refused with the documented error
  }
  // Documented: Parse(Format(s)) == s. A formatted scene that is refused or differs is a finding.
  try {
    const sim_hil::Scenario again = sim_hil::ParseScenario(sim_hil::FormatScenario(scene), "formatted.txt");
    if (!SameObjects(scene, again)) Finding("scene: Parse(Format(s)) differs from s");
  } catch (const sim_hil::ScenarioError& e) {
    Finding(std::string("scene: Format(s) is refused: ") + e.what());
  }
  return 0;
}

}  // namespace foresight::fuzz
