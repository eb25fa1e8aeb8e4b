// ParameterMapping: which device parameters a solve estimates.
//
// Every (device, slot) pair is either fixed (kept at its current value) or
// belongs to one unknown of the least-squares problem. Several pairs may share
// an unknown: that is how a method ties parameters across devices ("uniform":
// one value for all) or a model ties slots within a device (one antenna delay
// for transmitting and receiving).
#ifndef MACROCAL_PARAMETER_MAPPING_H_
#define MACROCAL_PARAMETER_MAPPING_H_

#include <cstdint>
#include <vector>

namespace macrocal {

enum class FixReason : uint8_t { kNone, kModel, kMethod };

class ParameterMapping {
 public:
  ParameterMapping(int32_t num_devices, int num_slots);

  void Fix(int32_t device, int slot, FixReason reason);
  void Tie(int32_t device_a, int slot_a, int32_t device_b, int slot_b);
  // Assigns unknown indices (in order of first member); call after the last
  // Fix/Tie and before any query. A class with a fixed member is fixed.
  void Finalize();

  int32_t num_devices() const { return num_devices_; }
  int num_slots() const { return num_slots_; }
  int32_t num_unknowns() const { return num_unknowns_; }
  // Unknown of (device, slot), or −1 when fixed.
  int32_t unknown(int32_t device, int slot) const {
    return unknown_[Key(device, slot)];
  }
  FixReason fix_reason(int32_t device, int slot) const;
  // Keys (device · num_slots + slot) sharing unknown u.
  const int64_t* members_begin(int32_t u) const {
    return members_.data() + member_start_[u];
  }
  const int64_t* members_end(int32_t u) const {
    return members_.data() + member_start_[u + 1];
  }
  // The device all members of u belong to, or −1 when shared across devices.
  int32_t owner(int32_t u) const { return owner_[u]; }
  int64_t Key(int32_t device, int slot) const {
    return static_cast<int64_t>(device) * num_slots_ + slot;
  }

 private:
  int64_t Root(int64_t key);
  int32_t num_devices_;
  int num_slots_;
  int32_t num_unknowns_ = 0;
  std::vector<int64_t> parent_;
  std::vector<FixReason> fixed_;  // per key: why it is fixed
  std::vector<int32_t> unknown_;
  std::vector<int64_t> member_start_;
  std::vector<int64_t> members_;
  std::vector<int32_t> owner_;
};

}  // namespace macrocal

#endif  // MACROCAL_PARAMETER_MAPPING_H_
