// Internal: Fast DDS participant and QoS set-up shared by the server and client.
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>

#include "pivot/dds/transport.hpp"

namespace pivot::dds::internal {

/// Participant QoS for the options: transports, buffers, announcement period, lease duration.
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const TransportOptions& options,
                                                             const std::string& name);
/// Creates the participant (nullptr on failure).
eprosima::fastdds::dds::DomainParticipant* create_participant(const TransportOptions& options,
                                                              const std::string& name);
/// Deletes every entity of the participant, then the participant.
void destroy_participant(eprosima::fastdds::dds::DomainParticipant* participant);

/// Reliable, volatile, KEEP_LAST(depth) with reallocating history (unbounded sequences).
eprosima::fastdds::dds::DataWriterQos stream_writer_qos(int depth);
eprosima::fastdds::dds::DataReaderQos stream_reader_qos(int depth);
/// Reliable, transient-local KEEP_LAST(1): the health topic.
eprosima::fastdds::dds::DataWriterQos latched_writer_qos();
eprosima::fastdds::dds::DataReaderQos latched_reader_qos();

/// "<hostname>-<pid>".
std::string host_pid();

}  // namespace pivot::dds::internal
