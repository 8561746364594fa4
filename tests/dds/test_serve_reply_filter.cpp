// The reply filter reads the client id in place from serialized replies: checked against replies
// serialized by the generated type support (the independent truth of the wire layout), for ids of
// every length class, both byte orders of the length, and data too short or malformed to tell.
// Also: pivot's participants turn Fast DDS's intraprocess delivery off (transport.cpp).
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "participant.hpp"
#include "preconditionPubSubTypes.h"

namespace pivot::dds::internal {
namespace {

std::vector<unsigned char> serialized(const std::string& client_id, int n_probabilities) {
  pivot_dds::ScoreReply r;
  r.request_id(0x0102030405060708ull);
  r.client_id(client_id);
  r.status(0);
  r.message("a message");
  r.probabilities().assign(static_cast<std::size_t>(n_probabilities), 0.25f);
  r.model_version("v1");
  pivot_dds::ScoreReplyPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&r)());
  EXPECT_TRUE(type.serialize(&r, &payload));
  return {payload.data, payload.data + payload.length};
}

TEST(ReplyFilter, MatchesExactlyTheRepliesOfItsClient) {
  const std::string ids[] = {"", "a", "vm-1234-0", std::string(300, 'x'), "ünï-côdé"};
  for (const std::string& id : ids) {
    for (int n : {0, 1, 256}) {
      const auto bytes = serialized(id, n);
      const auto len = static_cast<std::uint32_t>(bytes.size());
      EXPECT_TRUE(reply_may_be_for(bytes.data(), len, id)) << "'" << id << "' n " << n;
      for (const std::string& other : ids)
        if (other != id) {
          EXPECT_FALSE(reply_may_be_for(bytes.data(), len, other)) << id << other;
        }
      // Prefixes and extensions of the id are other ids.
      EXPECT_FALSE(reply_may_be_for(bytes.data(), len, id + "0"));
      if (!id.empty()) {
        EXPECT_FALSE(reply_may_be_for(bytes.data(), len, id.substr(0, id.size() - 1)));
      }
    }
  }
}

TEST(ReplyFilter, BigEndianLengthIsRead) {
  auto bytes = serialized("vm-7", 3);
  // Rewrite the encapsulation as big-endian CDR and the string length in that order.
  bytes[1] = 0;
  const unsigned char n[4] = {bytes[12], bytes[13], bytes[14], bytes[15]};
  for (int i = 0; i < 4; ++i) bytes[12 + static_cast<std::size_t>(i)] = n[3 - i];
  EXPECT_TRUE(reply_may_be_for(bytes.data(), static_cast<std::uint32_t>(bytes.size()), "vm-7"));
  EXPECT_FALSE(reply_may_be_for(bytes.data(), static_cast<std::uint32_t>(bytes.size()), "vm-8"));
}

TEST(ReplyFilter, UnreadableDataIsLeftToTheReader) {
  const auto bytes = serialized("vm-7", 0);
  EXPECT_TRUE(reply_may_be_for(nullptr, 0, "vm-7"));
  EXPECT_TRUE(reply_may_be_for(bytes.data(), 10, "vm-8"));  // shorter than the id's length field
  // A length field running past the end of the data.
  auto cut = bytes;
  cut.resize(18);
  EXPECT_TRUE(reply_may_be_for(cut.data(), static_cast<std::uint32_t>(cut.size()), "vm-8"));
  auto zero = bytes;
  zero[12] = zero[13] = zero[14] = zero[15] = 0;
  EXPECT_TRUE(reply_may_be_for(zero.data(), static_cast<std::uint32_t>(zero.size()), "vm-8"));
}

// Fast DDS 2.9 crashed deleting one of two participants of a process that it had connected
// intraprocess; pivot's first participant turns that delivery off for the process (unless the
// application chose a setting itself, which this test process does not).
TEST(Participants, TurnIntraprocessDeliveryOff) {
  namespace xml = eprosima::fastrtps::xmlparser;
  TransportOptions o;
  o.domain = 79;
  o.kind = TransportKind::kLoopback;
  auto* participant = create_participant(o, "intraprocess-test");
  ASSERT_NE(participant, nullptr);
  EXPECT_EQ(xml::XMLProfileManager::library_settings().intraprocess_delivery,
            eprosima::fastrtps::INTRAPROCESS_OFF);
  destroy_participant(participant);
}

}  // namespace
}  // namespace pivot::dds::internal
