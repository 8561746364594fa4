// MCAP: the streamed reader, the indexed reader (both orders, attachments, metadata), validate and
// recover on one input, with tight limits so that no input may take more than a few MiB.
#include <cstddef>
#include <cstdint>

#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/mcap_writer.hpp"

using namespace pivot::logs;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const MemorySource src(ByteView(data, size));
  ReaderOptions opt;
  opt.max_record_size = 1 << 22;
  opt.max_chunk_uncompressed_size = 1 << 22;
  opt.max_merge_bytes = 1 << 23;
  for (bool crcs : {true, false}) {
    opt.check_crcs = crcs;
    McapStreamReader stream(src, opt);
    Record r;
    bool done = false;
    while (!done && stream.next(r, done).is_ok()) {
    }
    McapReader reader;
    if (!reader.open(src, opt).is_ok()) continue;
    for (MessageOrder order : {MessageOrder::kLogTime, MessageOrder::kFile}) {
      ReadMessagesOptions o;
      o.order = order;
      std::uint64_t bytes = 0;
      (void)reader.read_messages(o, [&](const MessageEvent& e) {
        bytes += e.message.data.size();  // touch what the view claims
        return true;
      });
    }
    for (const AttachmentIndex& a : reader.attachment_indexes()) {
      Attachment out;
      (void)reader.read_attachment(a, out);
    }
    for (const MetadataIndex& m : reader.metadata_indexes()) {
      Metadata out;
      (void)reader.read_metadata(m, out);
    }
  }
  (void)validate_mcap(src, opt);
  Bytes recovered;
  MemorySink sink(recovered);
  RecoveryReport report;
  if (recover_mcap(src, sink, report).is_ok()) {
    // What recovery writes must itself be a valid file.
    const MemorySource again(ByteView(recovered.data(), recovered.size()));
    const Status s = validate_mcap(again, opt);
    if (!s.is_ok()) __builtin_trap();
  }
  return 0;
}
