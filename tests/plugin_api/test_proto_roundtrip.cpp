// Every message of the ABI's contracts survives serialize -> parse, binary
// and text, with every field set (so a renumbered or retyped field shows).
#include <gtest/gtest.h>

#include <google/protobuf/text_format.h>
#include <google/protobuf/util/message_differencer.h>

#include "frame.pb.h"
#include "mission.pb.h"
#include "params.pb.h"
#include "plan.pb.h"
#include "plugin.pb.h"

namespace pb = google::protobuf;

namespace {

// Sets every scalar field (and one element of each repeated/message field)
// to a distinct non-default value, recursively.
void fill(pb::Message& m, int depth = 0) {
  const pb::Descriptor* d = m.GetDescriptor();
  const pb::Reflection* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    if (f->containing_oneof() && f->index_in_oneof() != 0) continue;  // one member per oneof
    const int v = 7 + i + depth * 13;
    if (f->is_repeated()) {
      if (f->is_map()) continue;
      switch (f->cpp_type()) {
        case pb::FieldDescriptor::CPPTYPE_STRING: r->AddString(&m, f, "s" + std::to_string(v)); break;
        case pb::FieldDescriptor::CPPTYPE_MESSAGE:
          if (depth < 4) fill(*r->AddMessage(&m, f), depth + 1);
          break;
        case pb::FieldDescriptor::CPPTYPE_DOUBLE: r->AddDouble(&m, f, v + 0.25); break;
        default: break;
      }
      continue;
    }
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_STRING: r->SetString(&m, f, "value " + std::to_string(v)); break;
      case pb::FieldDescriptor::CPPTYPE_DOUBLE: r->SetDouble(&m, f, v + 0.5); break;
      case pb::FieldDescriptor::CPPTYPE_INT32: r->SetInt32(&m, f, v); break;
      case pb::FieldDescriptor::CPPTYPE_INT64: r->SetInt64(&m, f, -v); break;
      case pb::FieldDescriptor::CPPTYPE_UINT32: r->SetUInt32(&m, f, v); break;
      case pb::FieldDescriptor::CPPTYPE_UINT64: r->SetUInt64(&m, f, v * 1000ull); break;
      case pb::FieldDescriptor::CPPTYPE_BOOL: r->SetBool(&m, f, true); break;
      case pb::FieldDescriptor::CPPTYPE_ENUM:
        r->SetEnum(&m, f, f->enum_type()->value(f->enum_type()->value_count() - 1));
        break;
      case pb::FieldDescriptor::CPPTYPE_MESSAGE:
        if (depth < 4) fill(*r->MutableMessage(&m, f), depth + 1);
        break;
      default: break;
    }
  }
}

template <class M>
void expect_round_trip() {
  M original;
  fill(original);
  ASSERT_GT(original.ByteSizeLong(), 0u) << M::descriptor()->full_name();
  M binary;
  ASSERT_TRUE(binary.ParseFromString(original.SerializeAsString()));
  EXPECT_TRUE(pb::util::MessageDifferencer::Equals(original, binary)) << M::descriptor()->full_name();
  std::string text;
  ASSERT_TRUE(pb::TextFormat::PrintToString(original, &text));
  M from_text;
  ASSERT_TRUE(pb::TextFormat::ParseFromString(text, &from_text)) << text;
  EXPECT_TRUE(pb::util::MessageDifferencer::Equals(original, from_text)) << text;
}

}  // namespace

TEST(ProtoRoundTrip, EveryContractMessage) {
  expect_round_trip<aie::v1::ParamValue>();
  expect_round_trip<aie::v1::Param>();
  expect_round_trip<aie::v1::ParamSet>();
  expect_round_trip<aie::v1::ParamSpec>();
  expect_round_trip<aie::v1::PluginDescriptor>();
  expect_round_trip<aie::v1::ClassProbability>();
  expect_round_trip<aie::v1::ClassifierResult>();
  expect_round_trip<aie::v1::ImageMetrics>();
  expect_round_trip<aie::v1::FrameAssessment>();
  expect_round_trip<aie::v1::Metric>();
  expect_round_trip<aie::v1::EnhancerMetrics>();
  expect_round_trip<aie::v1::Step>();
  expect_round_trip<aie::v1::Branch>();
  expect_round_trip<aie::v1::ParallelGroup>();
  expect_round_trip<aie::v1::Stage>();
  expect_round_trip<aie::v1::EnhancementPlan>();
  expect_round_trip<aie::v1::PluginRef>();
  expect_round_trip<aie::v1::SlamSettings>();
  expect_round_trip<aie::v1::Outputs>();
  expect_round_trip<aie::v1::MissionConfig>();
}

TEST(ProtoRoundTrip, OptionalMetricsKeepPresence) {
  aie::v1::ImageMetrics m;
  m.set_uism(0.0);  // set to zero is not the same as absent
  aie::v1::ImageMetrics back;
  ASSERT_TRUE(back.ParseFromString(m.SerializeAsString()));
  EXPECT_TRUE(back.has_uism());
  EXPECT_FALSE(back.has_brightness());
}
