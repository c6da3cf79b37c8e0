//! A parameter service's reply reaches its client even when the client's reply reader did not
//! exist when the server took the request (`node::shell::reply_gate`). A client sends its
//! request once its own side has matched the server; the server's discovery of the client's
//! reader can come later, and a volatile writer sends a newly matched reader nothing written
//! before the match: without the gate the reply is lost and the call times out (a parameter
//! call of a composed velocity controller, once in a CI run).
//!
//! The order is forced: the server is a uvss shell in this process; the client, a participant
//! of its own, sends `set_parameters` with no reply reader, waits for the change on
//! `/parameter_events` (written after the parameter is set and before the reply), and only then
//! creates its reply reader. The reply must come because the reader matched, not because the
//! gate gave up waiting (it writes the reply anyway after a second); and a second request, with
//! the reader there, is answered the same way.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

mod common;

use std::time::Duration;

use futures::StreamExt;
use ros2_client::parameters::raw::ParameterEvent;
use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
use ros2_client::{Parameter, ParameterValue};
use rustdds::no_key::{DataReader, DataWriter};
use rustdds::{
    CDRDeserializerAdapter, CDRSerializerAdapter, DataReaderStatus, DataWriterStatus,
    DomainParticipant, RTPSEntity, SampleIdentity, SequenceNumber, StatusEvented, TopicKind,
    WriteOptionsBuilder,
};
use uvss_nodes::node::shell::{reply_gate, Shell};

/// The served node's parameters.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
struct Gain {
    gain: f64,
}

const WAIT: Duration = Duration::from_secs(30);

fn topic(p: &DomainParticipant, name: &str, type_name: &str) -> rustdds::Topic {
    p.create_topic(
        name.to_string(),
        type_name.to_string(),
        &common::reliable_volatile_qos(10),
        TopicKind::NoKey,
    )
    .unwrap()
}

fn reader<T: serde::de::DeserializeOwned + 'static>(
    p: &DomainParticipant,
    name: &str,
    type_name: &str,
) -> DataReader<T, CDRDeserializerAdapter<T>> {
    p.create_subscriber(&common::reliable_volatile_qos(10))
        .unwrap()
        .create_datareader_no_key(&topic(p, name, type_name), None)
        .unwrap()
}

async fn matched_writer<T: 'static>(reader: &DataReader<T, CDRDeserializerAdapter<T>>) {
    let mut events = reader.as_async_status_stream();
    while !matches!(
        events.next().await,
        Some(DataReaderStatus::SubscriptionMatched { .. })
    ) {}
}

#[test]
fn a_reply_to_a_client_whose_reader_came_late_reaches_it() {
    std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let args = ["--ros-args", "-r", "__ns:=/reply_test"].map(String::from);
        let (mut shell, _, _live) =
            Shell::start_with_params("server", args.to_vec(), &Gain { gain: 1.0 }, |_, _| Ok(()))
                .unwrap();
        shell.spawn_spinner().unwrap();

        let client = common::loopback_participant();
        let events = reader::<ParameterEvent>(
            &client,
            "rt/parameter_events",
            "rcl_interfaces::msg::dds_::ParameterEvent_",
        );
        let requests: DataWriter<SetParametersRequest, CDRSerializerAdapter<_>> = client
            .create_publisher(&common::reliable_volatile_qos(10))
            .unwrap()
            .create_datawriter_no_key(
                &topic(
                    &client,
                    "rq/reply_test/server/set_parametersRequest",
                    "rcl_interfaces::srv::dds_::SetParameters_Request_",
                ),
                None,
            )
            .unwrap();
        tokio::time::timeout(WAIT, async {
            matched_writer(&events).await;
            let mut status = requests.as_async_status_stream();
            while !matches!(
                status.next().await,
                Some(DataWriterStatus::PublicationMatched { .. })
            ) {}
        })
        .await
        .expect("the client never matched the server");

        let send = |n: i64| {
            let request = SetParametersRequest {
                parameter: vec![Parameter {
                    name: "gain".into(),
                    value: ParameterValue::Double(n as f64 + 1.0),
                }
                .into()],
            };
            let identity = SampleIdentity {
                writer_guid: requests.guid(),
                sequence_number: SequenceNumber::from(n),
            };
            requests
                .write_with_options(
                    request,
                    WriteOptionsBuilder::new()
                        .related_sample_identity(identity)
                        .build(),
                )
                .unwrap();
        };
        send(1);
        let mut changes = events.async_sample_stream();
        let event = tokio::time::timeout(WAIT, changes.next())
            .await
            .expect("the server never set the parameter")
            .unwrap()
            .unwrap()
            .into_value();
        assert_eq!(event.changed_parameters[0].name, "gain");

        // The server has set the parameter and is at its reply: only now the reply reader.
        let replies = reader::<SetParametersResponse>(
            &client,
            "rr/reply_test/server/set_parametersReply",
            "rcl_interfaces::srv::dds_::SetParameters_Response_",
        );
        let mut replies = replies.async_sample_stream();
        for n in [1, 2] {
            if n == 2 {
                send(2);
            }
            let reply = tokio::time::timeout(WAIT, replies.next())
                .await
                .unwrap_or_else(|_| panic!("reply {n} never reached the client"))
                .unwrap()
                .unwrap()
                .into_value();
            assert!(reply.results[0].successful, "{:?}", reply.results[0]);
            assert_eq!(
                reply_gate::replies_without_reader(),
                0,
                "reply {n} went out without waiting for the client's reader"
            );
        }
    });
}
