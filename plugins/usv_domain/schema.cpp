#include "usv_domain/schema.hpp"

#include "prefmarl/core/error.hpp"

namespace prefmarl::usv {
namespace {

std::string FieldList(const std::vector<StateFieldSpec>& fields) {
  std::string text;
  for (const StateFieldSpec& field : fields) {
    text += (text.empty() ? "" : ", ") + field.name + (field.type == FieldType::kCount ? " (count)" : "");
  }
  return text.empty() ? "none" : text;
}

}  // namespace

std::vector<StateFieldSpec> StateFields() {
  return {{"theta", FieldType::kReal}, {"v", FieldType::kReal}, {"life", FieldType::kCount}};
}

std::vector<std::string> PairFlags() { return {kInRangeFlag}; }

void RequireGameStateFields(const std::vector<StateFieldSpec>& declared, const std::string& who) {
  if (declared == StateFields()) return;
  throw ConfigError(who + " reads the state fields " + FieldList(StateFields()) + " of usv_pursuit's records, in that order; " +
                    "the environment declares " + FieldList(declared));
}

int InRangeFlag(const EpisodeRecord& episode, const std::string& who) {
  const int flag = episode.PairFlagIndex(kInRangeFlag);
  if (flag >= 0) return flag;
  std::string flags;
  for (const std::string& name : episode.pair_flags) flags += (flags.empty() ? "" : ", ") + name;
  throw FileError(who + ": episode " + std::to_string(episode.id) + " has no pair flag '" + kInRangeFlag +
                  "' (usv_pursuit's attack range); its environment declares " + (flags.empty() ? "none" : flags));
}

}  // namespace prefmarl::usv
