//! What a node runs on: the shell (command line, parameters, the DDS participant, publishers and
//! subscriptions, diagnostics, logging), the in-process bus, raw CDR messages, when it stops,
//! and the realtime pace and scheduling priority of its loop.

pub mod dds_log;
pub mod intra;
pub mod merge;
pub mod pacer;
pub mod priority;
pub mod raw;
pub mod shell;
pub mod stop;
