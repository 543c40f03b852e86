// libFuzzer target: the campaign YAML reader (parse_campaign, libyaml underneath). Every input
// must end in a Campaign or a CampaignError.
#include "thicken/campaign.hpp"
#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    thicken::parse_campaign(std::string(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
  } catch (const thicken::CampaignError&) {
  }
  return 0;
}
