#pragma once
// CRC32C (Castagnoli polynomial 0x1EDC6F41, reflected 0x82F63B78): the checksum that guards
// every record of our on-disk formats. Uses the SSE4.2 crc32 instruction when the build
// targets it (x86-64-v3 does), a table-driven software loop otherwise; both give equal values.

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace spirl::io {

// Returns CRC32C of `data`, e.g. Crc32c("123456789") == 0xE3069283.
uint32_t Crc32c(std::string_view data);

// Continues a checksum: Crc32cExtend(Crc32c(a), b) == Crc32c(a + b); Crc32cExtend(0, x) ==
// Crc32c(x).
uint32_t Crc32cExtend(uint32_t crc, const void* data, size_t size);

// The portable table-driven implementation, exposed so tests can compare it with the
// hardware path. Same contract as Crc32cExtend.
uint32_t Crc32cExtendPortable(uint32_t crc, const void* data, size_t size);

}  // namespace spirl::io
