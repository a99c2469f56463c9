#include "prefmarl/hash.hpp"

#include <cstdio>

namespace prefmarl {

std::string Fnv1a64::Hex() const {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(hash_));
  return text;
}

}  // namespace prefmarl
