#include "dds/envelope_serdata.hpp"

#include <dds/ddsi/q_radmin.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <type_traits>

#include "icom_dds.h"

namespace icom::internal::dds {

// ---- the serialised form ------------------------------------------------------------------------------

namespace {

constexpr std::size_t kFixed = sizeof(icom_dds_Envelope2::fields);
static_assert(kEnvelopePrefix == 4 + kFixed + 4, "prefix: encapsulation, fixed block, sequence length");
static_assert(kSlotHeadroom >= kEnvelopePrefix && kSlotHeadroom % 64 == 0);
static_assert(kSlotTailroom >= 4);

constexpr std::uint8_t kCdrLe = 0x01;  // XCDR1, little-endian: the identifier's bytes are 0x00 0x01

std::uint32_t padded(std::uint64_t size) noexcept {
  return static_cast<std::uint32_t>((size + 3) / 4 * 4);
}

std::uint32_t load_u32(const std::byte* at, bool little) noexcept {
  const auto b = [&](int i) { return static_cast<std::uint32_t>(std::to_integer<std::uint8_t>(at[i])); };
  return little ? b(0) | b(1) << 8 | b(2) << 16 | b(3) << 24 : b(3) | b(2) << 8 | b(1) << 16 | b(0) << 24;
}

}  // namespace

std::uint32_t write_prefix(std::byte* out, const std::uint8_t* fields, std::uint32_t payload_size) noexcept {
  const std::uint32_t size = padded(std::uint64_t{kEnvelopePrefix} + payload_size);
  const auto pad = static_cast<std::uint8_t>(size - kEnvelopePrefix - payload_size);
  out[0] = std::byte{0};
  out[1] = std::byte{kCdrLe};
  out[2] = std::byte{0};
  out[3] = std::byte{pad};  // options (big-endian); the low two bits count the padding bytes
  std::memcpy(out + 4, fields, kFixed);
  for (int i = 0; i < 4; ++i)
    out[4 + kFixed + i] = std::byte{static_cast<std::uint8_t>(payload_size >> (8 * i))};
  std::memset(out + kEnvelopePrefix + payload_size, 0, pad);
  return size;
}

// ---- serdata ----------------------------------------------------------------------------------------------

namespace {

// A serialised envelope (SDK_DATA) or the nothing that stands for the key of a keyless topic
// (SDK_KEY, and the untyped serdata of the instance map): no block then.
struct EnvelopeSerdata {
  ddsi_serdata c;
  Recycler* recycler;  // counted reference; nullptr without a block
  Block block;
  std::size_t offset;  // the sample's first byte in block
  std::uint32_t size;  // the sample's size, encapsulation header and padding included
  bool received;       // made by from_ser / from_ser_iov: nobody will send it again
  bool inline_bytes;   // a small sample: in this allocation, after the struct (no block)
};
static_assert(std::is_standard_layout_v<EnvelopeSerdata>, "Cyclone sees the ddsi_serdata at offset 0");

struct EnvelopeSertype {
  ddsi_sertype c;
  Recycler* recycler;  // counted reference
};
static_assert(std::is_standard_layout_v<EnvelopeSertype>, "Cyclone sees the ddsi_sertype at offset 0");

EnvelopeSerdata* from_c(ddsi_serdata* d) noexcept {
  return reinterpret_cast<EnvelopeSerdata*>(d);
}
const EnvelopeSerdata* from_c(const ddsi_serdata* d) noexcept {
  return reinterpret_cast<const EnvelopeSerdata*>(d);
}
Recycler* recycler_of(const ddsi_sertype* type) noexcept {
  return reinterpret_cast<const EnvelopeSertype*>(type)->recycler;
}
const std::byte* bytes_of(const EnvelopeSerdata* d) noexcept {
  return d->block.data + d->offset;
}

// A serdata without a block (kind SDK_KEY).
EnvelopeSerdata* make_key(const ddsi_sertype* type) noexcept {
  auto* d = new (std::nothrow) EnvelopeSerdata{};
  if (d == nullptr) return nullptr;
  ddsi_serdata_init(&d->c, type, SDK_KEY);
  d->c.hash = type->serdata_basehash;  // keyless: one instance
  return d;
}

ddsi_serdata* key_of(const ddsi_sertype* type) noexcept {
  EnvelopeSerdata* d = make_key(type);
  return d != nullptr ? &d->c : nullptr;
}

// Where a serdata of ours puts a sample in its block: an envelope's payload then starts at
// kSlotHeadroom, 64-byte aligned, where a slot's data starts, so that a reader's slot can
// adopt the block (DdsTransport::adopt) with the payload as aligned as in a slot of its own.
constexpr std::size_t kSampleOffset = kSlotHeadroom - kEnvelopePrefix;

// Below Recycler::kMinKept a sample lives in its serdata's own allocation: one heap allocation
// per sample, as with Cyclone's default serdata (a serdata and a block, two, cost a 64-byte
// and a 4 KiB round trip several per cent).
constexpr std::size_t kInlineMax = Recycler::kMinKept - 1;

// A serdata owning `size` bytes at kSampleOffset of a fresh block, or inline for a small
// sample (the padding to 4 zeroed either way).
EnvelopeSerdata* make_sized(const ddsi_sertype* type, ddsi_serdata_kind kind, std::size_t size) noexcept {
  if (size > UINT32_MAX - 4) return nullptr;
  if (padded(size) <= kInlineMax) {
    void* memory = ::operator new(sizeof(EnvelopeSerdata) + padded(size), std::nothrow);
    if (memory == nullptr) return nullptr;
    auto* d = new (memory) EnvelopeSerdata{};
    d->inline_bytes = true;
    d->block = {reinterpret_cast<std::byte*>(d + 1), padded(size)};
    d->size = static_cast<std::uint32_t>(size);
    std::memset(d->block.data + size, 0, padded(size) - size);
    ddsi_serdata_init(&d->c, type, kind);
    d->c.hash = type->serdata_basehash;
    return d;
  }
  auto* d = new (std::nothrow) EnvelopeSerdata{};
  if (d == nullptr) return nullptr;
  Recycler* recycler = recycler_of(type);
  const std::size_t capacity = kSampleOffset + padded(size) + kSlotTailroom;
  d->block = recycler->acquire(capacity);
  if (d->block.data == nullptr) {
    delete d;
    return nullptr;
  }
  recycler->retain();
  d->recycler = recycler;
  d->offset = kSampleOffset;
  d->size = static_cast<std::uint32_t>(size);
  std::memset(d->block.data + kSampleOffset + size, 0, padded(size) - size);
  ddsi_serdata_init(&d->c, type, kind);
  d->c.hash = type->serdata_basehash;
  return d;
}

void serdata_free(ddsi_serdata* dc) {
  auto* d = from_c(dc);
  if (d->inline_bytes) {
    static_assert(std::is_trivially_destructible_v<EnvelopeSerdata>);
    ::operator delete(d);
    return;
  }
  if (d->recycler != nullptr) {
    d->recycler->release(d->block);
    d->recycler->drop();
  }
  delete d;
}

bool serdata_eqkey(const ddsi_serdata*, const ddsi_serdata*) {
  return true;  // keyless
}

uint32_t serdata_get_size(const ddsi_serdata* d) {
  return from_c(d)->size;
}

ddsi_serdata* serdata_from_ser(const ddsi_sertype* type, ddsi_serdata_kind kind, const nn_rdata* fragchain,
                               size_t size) {
  if (kind != SDK_DATA) return key_of(type);
  EnvelopeSerdata* d = make_sized(type, kind, size);
  if (d == nullptr) return nullptr;
  // The fragments cover [0, size) in order (they may overlap; Cyclone passes complete samples).
  std::size_t off = 0;
  for (const nn_rdata* f = fragchain; f != nullptr && off < size; f = f->nextfrag) {
    if (f->min > off) break;  // a hole: refused below
    const std::size_t end = std::min<std::size_t>(f->maxp1, size);
    if (end <= off) continue;
    const unsigned char* payload = NN_RMSG_PAYLOADOFF(f->rmsg, NN_RDATA_PAYLOAD_OFF(f));
    std::memcpy(d->block.data + d->offset + off, payload + (off - f->min), end - off);
    off = end;
  }
  if (off != size) {
    serdata_free(&d->c);
    return nullptr;
  }
  d->received = true;
  return &d->c;
}

ddsi_serdata* serdata_from_ser_iov(const ddsi_sertype* type, ddsi_serdata_kind kind, ddsrt_msg_iovlen_t niov,
                                   const ddsrt_iovec_t* iov, size_t size) {
  if (kind != SDK_DATA) return key_of(type);
  EnvelopeSerdata* d = make_sized(type, kind, size);
  if (d == nullptr) return nullptr;
  std::size_t off = 0;
  for (ddsrt_msg_iovlen_t i = 0; i < niov && off < size; ++i) {
    const std::size_t n = std::min<std::size_t>(iov[i].iov_len, size - off);
    std::memcpy(d->block.data + d->offset + off, iov[i].iov_base, n);
    off += n;
  }
  if (off != size) {
    serdata_free(&d->c);
    return nullptr;
  }
  d->received = true;
  return &d->c;
}

ddsi_serdata* serdata_from_keyhash(const ddsi_sertype* type, const ddsi_keyhash*) {
  return key_of(type);
}

// An envelope sample's serialised form at `out` (room for its padded size).
void serialise(std::byte* out, const icom_dds_Envelope2& envelope) noexcept {
  const std::uint32_t length = envelope.data._length;
  write_prefix(out, envelope.fields, length);
  if (length != 0) std::memcpy(out + kEnvelopePrefix, envelope.data._buffer, length);
}

ddsi_serdata* serdata_from_sample(const ddsi_sertype* type, ddsi_serdata_kind kind, const void* sample) {
  if (kind != SDK_DATA) return key_of(type);
  const auto* envelope = static_cast<const icom_dds_Envelope2*>(sample);
  const std::uint32_t length = envelope->data._length;
  if (length != 0 && envelope->data._buffer == nullptr) return nullptr;
  const std::uint64_t unpadded = std::uint64_t{kEnvelopePrefix} + length;
  if (unpadded > UINT32_MAX - 4) return nullptr;
  EnvelopeSerdata* d = make_sized(type, kind, padded(unpadded));
  if (d == nullptr) return nullptr;
  serialise(d->block.data + d->offset, *envelope);
  return &d->c;
}

void serdata_to_ser(const ddsi_serdata* dc, size_t off, size_t sz, void* buf) {
  const auto* d = from_c(dc);
  std::memcpy(buf, bytes_of(d) + off, sz);  // off + sz <= size: the block holds the padding too
}

ddsi_serdata* serdata_to_ser_ref(const ddsi_serdata* dc, size_t off, size_t sz, ddsrt_iovec_t* ref) {
  const auto* d = from_c(dc);
  ref->iov_base = const_cast<std::byte*>(bytes_of(d) + off);
  ref->iov_len = static_cast<decltype(ref->iov_len)>(sz);
  return ddsi_serdata_ref(dc);
}

void serdata_to_ser_unref(ddsi_serdata* d, const ddsrt_iovec_t*) {
  ddsi_serdata_unref(d);
}

// For dds_read/dds_take of the sample type (icom itself takes the serialised bytes).
bool serdata_to_sample(const ddsi_serdata* dc, void* sample, void**, void*) {
  const auto* d = from_c(dc);
  auto* envelope = static_cast<icom_dds_Envelope2*>(sample);
  if (d->c.kind != SDK_DATA) return true;
  if (d->size < kEnvelopePrefix) return false;
  const std::byte* bytes = bytes_of(d);
  const bool little = (std::to_integer<std::uint8_t>(bytes[1]) & 1) != 0;
  const std::uint32_t length = load_u32(bytes + 4 + kFixed, little);
  if (length > d->size - kEnvelopePrefix) return false;
  if (envelope->data._buffer == nullptr || envelope->data._maximum < length) {
    auto* grown = static_cast<std::uint8_t*>(dds_alloc(std::max<std::uint32_t>(length, 1)));
    if (grown == nullptr) return false;
    if (envelope->data._release && envelope->data._buffer != nullptr) dds_free(envelope->data._buffer);
    envelope->data._buffer = grown;
    envelope->data._maximum = length;
    envelope->data._release = true;
  }
  std::memcpy(envelope->fields, bytes + 4, kFixed);
  if (length != 0) std::memcpy(envelope->data._buffer, bytes + kEnvelopePrefix, length);
  envelope->data._length = length;
  return true;
}

ddsi_serdata* serdata_to_untyped(const ddsi_serdata* dc) {
  EnvelopeSerdata* d = make_key(dc->type);
  if (d == nullptr) return nullptr;
  d->c.type = nullptr;  // untyped: may outlive the sertype
  return &d->c;
}

bool serdata_untyped_to_sample(const ddsi_sertype*, const ddsi_serdata*, void* sample, void**, void*) {
  auto* envelope = static_cast<icom_dds_Envelope2*>(sample);
  std::memset(envelope->fields, 0, kFixed);  // keyless: no key fields to fill in
  envelope->data._length = 0;
  return true;
}

size_t serdata_print(const ddsi_sertype*, const ddsi_serdata* dc, char* buf, size_t size) {
  const int n = std::snprintf(buf, size, "icom envelope, %u bytes", static_cast<unsigned>(from_c(dc)->size));
  return n < 0 ? 0 : static_cast<size_t>(n);
}

void serdata_get_keyhash(const ddsi_serdata*, ddsi_keyhash* buf, bool) {
  std::memset(buf->value, 0, sizeof buf->value);  // keyless
}

#ifdef DDS_HAS_SHM
uint32_t serdata_iox_size(const ddsi_serdata*) {
  return 0;  // icom's topics never use Cyclone's iceoryx path
}
ddsi_serdata* serdata_from_iox(const ddsi_sertype*, ddsi_serdata_kind, void*, void*) {
  return nullptr;
}
#endif

const ddsi_serdata_ops kSerdataOps = {
    serdata_eqkey,        serdata_get_size,    serdata_from_ser,    serdata_from_ser_iov,
    serdata_from_keyhash, serdata_from_sample, serdata_to_ser,      serdata_to_ser_ref,
    serdata_to_ser_unref, serdata_to_sample,   serdata_to_untyped,  serdata_untyped_to_sample,
    serdata_free,         serdata_print,       serdata_get_keyhash,
#ifdef DDS_HAS_SHM
    serdata_iox_size,     serdata_from_iox,
#endif
};

// ---- sertype ----------------------------------------------------------------------------------------------

void sertype_free(ddsi_sertype* tc) {
  auto* t = reinterpret_cast<EnvelopeSertype*>(tc);
  ddsi_sertype_fini(tc);
  t->recycler->drop();
  delete t;
}

void sertype_zero_samples(const ddsi_sertype*, void* samples, size_t count) {
  std::memset(samples, 0, sizeof(icom_dds_Envelope2) * count);
}

void sertype_realloc_samples(void** ptrs, const ddsi_sertype*, void* old, size_t oldcount, size_t count) {
  constexpr std::size_t size = sizeof(icom_dds_Envelope2);
  auto* samples = static_cast<char*>(oldcount == count ? old : dds_realloc(old, size * count));
  if (samples != nullptr && count > oldcount)
    std::memset(samples + size * oldcount, 0, size * (count - oldcount));
  for (size_t i = 0; i < count; ++i) ptrs[i] = samples != nullptr ? samples + size * i : nullptr;
}

void sertype_free_samples(const ddsi_sertype*, void** ptrs, size_t count, dds_free_op_t op) {
  if (count == 0 || ptrs[0] == nullptr) return;
  if ((op & DDS_FREE_CONTENTS_BIT) != 0) {
    for (size_t i = 0; i < count; ++i) {
      auto* envelope = static_cast<icom_dds_Envelope2*>(ptrs[i]);
      if (envelope->data._release && envelope->data._buffer != nullptr) dds_free(envelope->data._buffer);
      envelope->data._buffer = nullptr;
      envelope->data._length = envelope->data._maximum = 0;
      envelope->data._release = false;
    }
  }
  if ((op & DDS_FREE_ALL_BIT) != 0) dds_free(ptrs[0]);
}

bool sertype_equal(const ddsi_sertype*, const ddsi_sertype*) {
  return true;  // same name and operations: the same type (whichever recycler it carries)
}

uint32_t sertype_hash(const ddsi_sertype*) {
  return 0x1c0e2u;
}

size_t sertype_serialized_size(const ddsi_sertype*, const void* sample) {
  return padded(std::uint64_t{kEnvelopePrefix} +
                static_cast<const icom_dds_Envelope2*>(sample)->data._length);
}

bool sertype_serialize_into(const ddsi_sertype*, const void* sample, void* dst, size_t dst_size) {
  const auto* envelope = static_cast<const icom_dds_Envelope2*>(sample);
  const std::uint32_t length = envelope->data._length;
  const std::uint32_t size = padded(std::uint64_t{kEnvelopePrefix} + length);
  if (dst_size < size || (length != 0 && envelope->data._buffer == nullptr)) return false;
  serialise(static_cast<std::byte*>(dst), *envelope);
  return true;
}

const ddsi_sertype_ops kSertypeOps = {
    ddsi_sertype_v0,
    nullptr,  // arg
    sertype_free,
    sertype_zero_samples,
    sertype_realloc_samples,
    sertype_free_samples,
    sertype_equal,
    sertype_hash,
    nullptr,  // type_id: no XTypes type information (as idlc -t)
    nullptr,  // type_map
    nullptr,  // type_info
    nullptr,  // derive_sertype: one serialised form (XCDR1)
    sertype_serialized_size,
    sertype_serialize_into,
};

}  // namespace

ddsi_sertype* make_envelope_sertype(Recycler* recycler) {
  auto* t = new EnvelopeSertype{};
  ddsi_sertype_init_flags(&t->c, icom_dds_Envelope2_desc.m_typename, &kSertypeOps, &kSerdataOps,
                          DDSI_SERTYPE_FLAG_TOPICKIND_NO_KEY);
  t->c.allowed_data_representation = DDS_DATA_REPRESENTATION_FLAG_XCDR1 | DDS_DATA_REPRESENTATION_FLAG_XCDR2;
  recycler->retain();
  t->recycler = recycler;
  return &t->c;
}

bool is_envelope_sertype(const ddsi_sertype* type) noexcept {
  return type != nullptr && type->serdata_ops == &kSerdataOps;
}

ddsi_serdata* make_serialised(const ddsi_sertype* type, Recycler* recycler, Block block, std::size_t offset,
                              std::uint32_t size) noexcept {
  auto* d = new (std::nothrow) EnvelopeSerdata{};
  if (d == nullptr) {
    recycler->release(block);
    return nullptr;
  }
  recycler->retain();
  d->recycler = recycler;
  d->block = block;
  d->offset = offset;
  d->size = size;
  ddsi_serdata_init(&d->c, type, SDK_DATA);
  d->c.hash = type->serdata_basehash;
  return &d->c;
}

bool serialised_bytes(const ddsi_serdata* d, std::span<const std::byte>& bytes) noexcept {
  if (d->ops != &kSerdataOps) return false;
  const auto* ours = from_c(d);
  if (ours->block.data == nullptr) return false;
  bytes = {bytes_of(ours), ours->size};
  return true;
}

bool exchange_block(ddsi_serdata* dc, Block replacement, Block& taken, std::uint32_t max_refs) noexcept {
  if (dc->ops != &kSerdataOps || dc->kind != SDK_DATA) return false;
  auto* d = from_c(dc);
  if (!d->received || d->recycler == nullptr || ddsrt_atomic_ld32(&d->c.refc) > max_refs) return false;
  taken = d->block;
  d->block = replacement;
  d->offset = 0;
  d->size = 0;
  return true;
}

}  // namespace icom::internal::dds
