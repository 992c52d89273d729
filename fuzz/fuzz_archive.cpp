// libFuzzer harness of archives (checkpoints, policy files): any input is an archive or an
// error naming the problem; an archive writes back to the same bytes; one that holds actors
// loads them or says why not. An input that is not an archive is also tried as the section
// count and payload of one with a valid header (the checksums would stop the fuzzer at the
// header otherwise).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <stdexcept>
#include <vector>

#include <decpomdp/nn/serialize.hpp>
#include <decpomdp/ppo/actors.hpp>

namespace {

template <class T>
void put(std::vector<std::byte>& out, std::size_t at, T value) {
  std::memcpy(out.data() + at, &value, sizeof value);
}

// magic, version 1, the section count from the input's first 4 bytes, the rest as payload,
// both checksums right.
std::vector<std::byte> with_header(std::span<const std::byte> input) {
  std::vector<std::byte> out(32);
  std::memcpy(out.data(), "DPOMDPAR", 8);
  put<std::uint32_t>(out, 8, 1);
  std::uint32_t count = 0;
  std::memcpy(&count, input.data(), std::min<std::size_t>(4, input.size()));
  put<std::uint32_t>(out, 12, count);
  const auto payload = input.subspan(std::min<std::size_t>(4, input.size()));
  put<std::uint64_t>(out, 16, payload.size());
  put<std::uint32_t>(out, 24, decpomdp::nn::crc32(payload));
  put<std::uint32_t>(out, 28, decpomdp::nn::crc32(std::span<const std::byte>(out.data(), 28)));
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

void read(std::span<const std::byte> bytes) {
  try {
    const decpomdp::nn::Archive archive = decpomdp::nn::Archive::parse(bytes, "fuzz");
    const std::vector<std::byte> written = archive.bytes();
    if (decpomdp::nn::Archive::parse(written, "written").bytes() != written) std::abort();
    (void)decpomdp::ppo::Actors::load(archive);
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span<const std::uint8_t>(data, size));
  read(bytes);
  if (size < 8 || std::memcmp(data, "DPOMDPAR", 8) != 0) read(with_header(bytes));
  return 0;
}
