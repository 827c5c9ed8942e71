#pragma once
// Output files. Every file is written to a temporary name in the same folder and renamed
// into place, so a killed run never leaves a truncated file behind.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pelton/domain.hpp"

namespace pelton {

/// Writes `content` to `path` atomically (temporary file + rename). Throws std::runtime_error.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// CSV of samples: columns x[,y,z],rho,u[,v,w],p,domain,weight.
std::string samples_csv(const std::vector<std::pair<std::string, Samples>>& samples, const Tait& eos);

}  // namespace pelton
