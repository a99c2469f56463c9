#include "prefmarl/core/error.hpp"

namespace prefmarl {

Error::~Error() = default;
ConfigError::~ConfigError() = default;
PluginError::~PluginError() = default;
FileError::~FileError() = default;

}  // namespace prefmarl
