// Golden bytes of every contract message a plugin sees (params, plugin,
// frame, plan .proto), checked in under golden/ and parsed by today's
// generated code. A plugin built against an older plugin-api sends exactly
// those bytes, so a renumbered field (its bytes land in unknown fields), a
// retyped one (another wire type, or another value), or a removed one fails
// here. Adding a field passes: old bytes simply lack it.
//
// The values are derived from each field's number, not its position, so
// reordering declarations changes nothing. To add the golden file of a NEW
// message (never to "fix" a failing one): AIE_WRITE_GOLDEN=1 test_plugin_api.
// The mission (mission.proto) is the host's configuration, which no plugin
// receives, so it is not pinned here.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <google/protobuf/util/message_differencer.h>

#include "frame.pb.h"
#include "params.pb.h"
#include "plan.pb.h"
#include "plugin.pb.h"

namespace pb = google::protobuf;

namespace {

// Sets every field to a value derived from its number and depth (one element
// per repeated field); of each oneof, the member `variant` picks (modulo its
// size), so that the variants together cover every member.
void fill(pb::Message& m, int variant, int depth = 0) {
  const pb::Descriptor* d = m.GetDescriptor();
  const pb::Reflection* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    if (const pb::OneofDescriptor* o = f->real_containing_oneof())
      if (f->index_in_oneof() != variant % o->field_count()) continue;
    const int v = 7 + f->number() + depth * 13;
    const bool rep = f->is_repeated();
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_STRING: {
        const std::string s = "value " + std::to_string(v);
        rep ? r->AddString(&m, f, s) : r->SetString(&m, f, s);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_DOUBLE: rep ? r->AddDouble(&m, f, v + 0.5) : r->SetDouble(&m, f, v + 0.5); break;
      case pb::FieldDescriptor::CPPTYPE_FLOAT: rep ? r->AddFloat(&m, f, v + 0.5f) : r->SetFloat(&m, f, v + 0.5f); break;
      case pb::FieldDescriptor::CPPTYPE_INT32: rep ? r->AddInt32(&m, f, v) : r->SetInt32(&m, f, v); break;
      case pb::FieldDescriptor::CPPTYPE_INT64: rep ? r->AddInt64(&m, f, -v) : r->SetInt64(&m, f, -v); break;
      case pb::FieldDescriptor::CPPTYPE_UINT32: rep ? r->AddUInt32(&m, f, v) : r->SetUInt32(&m, f, v); break;
      case pb::FieldDescriptor::CPPTYPE_UINT64:
        rep ? r->AddUInt64(&m, f, v * 1000ull) : r->SetUInt64(&m, f, v * 1000ull);
        break;
      case pb::FieldDescriptor::CPPTYPE_BOOL: rep ? r->AddBool(&m, f, true) : r->SetBool(&m, f, true); break;
      case pb::FieldDescriptor::CPPTYPE_ENUM: {
        const pb::EnumValueDescriptor* e = f->enum_type()->value(f->enum_type()->value_count() - 1);
        rep ? r->AddEnum(&m, f, e) : r->SetEnum(&m, f, e);
        break;
      }
      case pb::FieldDescriptor::CPPTYPE_MESSAGE:
        if (depth < 4) fill(rep ? *r->AddMessage(&m, f) : *r->MutableMessage(&m, f), variant, depth + 1);
        break;
    }
  }
}

// The largest oneof of the message or any message inside it: how many
// variants cover every member.
int variants_of(const pb::Descriptor* d, int depth = 0) {
  int n = 1;
  for (int i = 0; i < d->oneof_decl_count(); ++i)
    if (!d->oneof_decl(i)->is_synthetic()) n = std::max(n, d->oneof_decl(i)->field_count());
  for (int i = 0; i < d->field_count(); ++i)
    if (d->field(i)->message_type() && depth < 4) n = std::max(n, variants_of(d->field(i)->message_type(), depth + 1));
  return n;
}

// Field numbers the parsing code did not know, anywhere in the message.
std::string unknown_fields(const pb::Message& m, const std::string& at = "") {
  std::string out;
  const pb::UnknownFieldSet& u = m.GetReflection()->GetUnknownFields(m);
  for (int i = 0; i < u.field_count(); ++i) out += " " + at + "#" + std::to_string(u.field(i).number());
  std::vector<const pb::FieldDescriptor*> set;
  m.GetReflection()->ListFields(m, &set);
  for (const auto* f : set) {
    if (f->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    if (f->is_repeated()) {
      for (int k = 0; k < m.GetReflection()->FieldSize(m, f); ++k)
        out += unknown_fields(m.GetReflection()->GetRepeatedMessage(m, f, k), at + f->name() + ".");
    } else {
      out += unknown_fields(m.GetReflection()->GetMessage(m, f), at + f->name() + ".");
    }
  }
  return out;
}

std::string golden_path(const std::string& message, int variant) {
  return std::string(AIE_GOLDEN_DIR) + "/" + message + "." + std::to_string(variant) + ".bin";
}

template <class M>
void expect_golden_parses() {
  const std::string name = M::descriptor()->name();
  const bool write = std::getenv("AIE_WRITE_GOLDEN") != nullptr;
  for (int variant = 0; variant < variants_of(M::descriptor()); ++variant) {
    SCOPED_TRACE(name + " variant " + std::to_string(variant));
    M expected;
    fill(expected, variant);
    ASSERT_GT(expected.ByteSizeLong(), 0u);
    const std::string path = golden_path(name, variant);
    if (write && !std::ifstream(path)) std::ofstream(path, std::ios::binary) << expected.SerializeAsString();
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << path << " is missing (a new message: run with AIE_WRITE_GOLDEN=1 once)";
    std::stringstream bytes;
    bytes << in.rdbuf();
    M parsed;
    ASSERT_TRUE(parsed.ParseFromString(bytes.str())) << path << " no longer parses";
    EXPECT_EQ(unknown_fields(parsed), "") << "fields of " << path << " that today's " << name
                                          << " does not know (renumbered or removed)";
    // Fields added since the golden bytes were written are absent from
    // them: only what the old bytes hold is compared.
    pb::util::MessageDifferencer diff;
    diff.set_scope(pb::util::MessageDifferencer::PARTIAL);
    std::string report;
    diff.ReportDifferencesToString(&report);
    EXPECT_TRUE(diff.Compare(parsed, expected)) << path << " reads differently today (a retyped field?):\n" << report;
  }
}

}  // namespace

TEST(ProtoGolden, EveryContractMessageReadsItsCheckedInBytes) {
  expect_golden_parses<aie::v1::ParamValue>();
  expect_golden_parses<aie::v1::Param>();
  expect_golden_parses<aie::v1::ParamSet>();
  expect_golden_parses<aie::v1::ParamSpec>();
  expect_golden_parses<aie::v1::PluginDescriptor>();
  expect_golden_parses<aie::v1::ClassProbability>();
  expect_golden_parses<aie::v1::ClassifierResult>();
  expect_golden_parses<aie::v1::ImageMetrics>();
  expect_golden_parses<aie::v1::FrameAssessment>();
  expect_golden_parses<aie::v1::Metric>();
  expect_golden_parses<aie::v1::EnhancerMetrics>();
  expect_golden_parses<aie::v1::Step>();
  expect_golden_parses<aie::v1::Branch>();
  expect_golden_parses<aie::v1::ParallelGroup>();
  expect_golden_parses<aie::v1::Stage>();
  expect_golden_parses<aie::v1::EnhancementPlan>();
}

// The check itself can fail: bytes of a field under another number, or of
// another wire type, are refused.
TEST(ProtoGolden, ARenumberedOrRetypedFieldIsCaught) {
  aie::v1::Metric m;
  m.set_name("gain");
  m.set_value(2.5);
  const std::string good = m.SerializeAsString();

  // value (2, double) written as field 3: what a renumbering does.
  std::string renumbered = good;
  ASSERT_EQ(static_cast<unsigned char>(renumbered[good.size() - 9]), (2u << 3) | 1u);
  renumbered[good.size() - 9] = static_cast<char>((3u << 3) | 1u);
  aie::v1::Metric a;
  ASSERT_TRUE(a.ParseFromString(renumbered));
  EXPECT_NE(unknown_fields(a), "");

  // value as a float (wire type 5): what retyping double to float does.
  std::string retyped = good.substr(0, good.size() - 9);
  retyped += static_cast<char>((2u << 3) | 5u);
  const float f = 2.5f;
  retyped.append(reinterpret_cast<const char*>(&f), sizeof f);
  aie::v1::Metric b;
  ASSERT_TRUE(b.ParseFromString(retyped));
  EXPECT_NE(unknown_fields(b), "");
  EXPECT_FALSE(b.value() == 2.5);
}

TEST(ProtoGolden, OptionalMetricsKeepPresence) {
  aie::v1::ImageMetrics m;
  m.set_uism(0.0);  // set to zero is not the same as absent
  aie::v1::ImageMetrics back;
  ASSERT_TRUE(back.ParseFromString(m.SerializeAsString()));
  EXPECT_TRUE(back.has_uism());
  EXPECT_FALSE(back.has_brightness());
}
