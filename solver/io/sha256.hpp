#pragma once
// SHA-256 (OpenSSL libcrypto EVP) as lower-case hex: the scene hash in every summary's provenance.
#include <string>
#include <string_view>

namespace lpbf::io {

std::string sha256_hex(std::string_view data);

}  // namespace lpbf::io
