//! Inter-process communication over iceoryx2: the message layouts ([`abi`]).

pub mod abi;
