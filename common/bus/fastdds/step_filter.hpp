#pragma once
// Fast DDS backend: the step filter of bus.hpp as a custom content filter class. The reader
// filters what arrives before it enters its history. Every participant registers the factory,
// which a Fast DDS writer needs to evaluate the filters its readers announce; whether a writer
// here then skips any sending was not seen (the reader's receive thread still wakes about
// twice per plant step: docs/dds.md, "Step filters"). Included by core.hpp only.
#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>

#include <charconv>
#include <cstdint>
#include <cstring>
#include <string>

#include "bus/bus.hpp"

namespace blf::bus::fastdds_impl {

namespace dds = eprosima::fastdds::dds;

// The filter class name announced in discovery; its expression is documentation only: the two
// parameters are the stride and the phase.
inline constexpr const char* kStepFilterClass = "BLF_STEP";
inline constexpr const char* kStepFilterExpression = "stamp.sim_step % %0 = %1";

// Where stamp.sim_step sits in a payload: after the 4-byte encapsulation, every stamped topic of
// idl/blf_msgs.idl starts with at most 8 bytes of keys, so the 8-aligned Provenance (whose first
// member it is) starts at byte 8 of the plain CDR (XCDR1) body. BusPairTest.StepFilter* in
// tests/integration/bus_test.cpp checks each key layout (one, two, 4 + 1 bytes, obstacle_id)
// and StateEstimate; a topic laid out otherwise would lose its due samples (an input timeout).
inline constexpr std::size_t kSimStepOffset = 4 + 8;

class StepContentFilter final : public dds::IContentFilter {
 public:
  explicit StepContentFilter(StepFilter f) : f_(f) {}
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo& /*info*/,
                const GUID_t& /*reader*/) const override {
    // Too short to hold a stamp: passed on, for the reader's own checks to refuse.
    if (payload.length < kSimStepOffset + 8) return true;
    std::uint64_t step = 0;
    std::memcpy(&step, payload.data + kSimStepOffset, sizeof step);
    if (payload.data[1] == 0) step = __builtin_bswap64(step);  // big-endian encapsulation
    return step % f_.stride == f_.phase;
  }

 private:
  StepFilter f_;
};

class StepFilterFactory final : public dds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char* filter_class_name, const char* /*type_name*/,
                                     const dds::TopicDataType* /*data_type*/,
                                     const char* /*filter_expression*/,
                                     const ParameterSeq& parameters,
                                     dds::IContentFilter*& filter_instance) override {
    if (std::strcmp(filter_class_name, kStepFilterClass) != 0)
      return ReturnCode_t::RETCODE_UNSUPPORTED;
    StepFilter f;
    if (parameters.length() != 2 || !parse(parameters[0], f.stride) ||
        !parse(parameters[1], f.phase) || f.stride == 0 || f.phase >= f.stride)
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    delete static_cast<StepContentFilter*>(filter_instance);  // an update replaces it
    filter_instance = new StepContentFilter(f);
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char* filter_class_name,
                                     dds::IContentFilter* filter_instance) override {
    if (std::strcmp(filter_class_name, kStepFilterClass) != 0)
      return ReturnCode_t::RETCODE_UNSUPPORTED;
    delete static_cast<StepContentFilter*>(filter_instance);
    return ReturnCode_t::RETCODE_OK;
  }

 private:
  static bool parse(const char* text, std::uint64_t& v) {
    if (text == nullptr) return false;
    const char* end = text + std::strlen(text);
    const auto [p, ec] = std::from_chars(text, end, v);
    return ec == std::errc() && p == end;
  }
};

}  // namespace blf::bus::fastdds_impl
