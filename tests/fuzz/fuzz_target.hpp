#pragma once
// libFuzzer entry point shared by the fuzz targets and their corpus-replay twins.
// A target returns normally for accepted input and for input rejected with lpbf::Error (a clear
// user-facing message is the correct answer to garbage); anything else — another exception
// type, a crash, a sanitizer report, a hang — is a bug.
#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
