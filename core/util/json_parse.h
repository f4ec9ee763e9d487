// The JSON parse that every reader shares (ReadJsonFile and the lenient readers of core/io).
#pragma once

#include <string>

#include "core/util/json.h"

namespace plantnerf {

// Parses `text` with nlohmann, refusing a duplicate key (UserError naming `context`: nlohmann
// would keep the last one silently). With allow_exceptions false a syntax error gives a
// discarded value instead of an exception (lenient readers retry with other text).
Json ParseJsonRefusingDuplicateKeys(const std::string& text, const std::string& context,
                                    bool allow_exceptions);

}  // namespace plantnerf
