//! Runtime injection: disturbances `piezogait inject` sends into a running multi-process run,
//! over the run's request-response service (`RunServices::inject`). Every multi-process run's
//! plant serves it; it takes the requests at its next rendezvous and applies, hashes and logs
//! each valid one exactly as a scheduled disturbance (so `replay` reproduces the run from
//! `events.csv`), then answers that injector alone with the rendezvous and simulation time it
//! landed at, or why it refused it (not valid for this run, not allowed by the run, another
//! protocol version). A refusal never ends a run.
//!
//! Each injector is a client of its own: up to [`MAX_INJECTORS`] inject at once, and more wait
//! for a free place rather than fail.

use std::fmt::Debug;
use std::time::{Duration, Instant};

use iceoryx2::node::Node;
use iceoryx2::port::client::Client;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::request_response::RequestResponseOpenError;
use iceoryx2::service::port_factory::client::ClientCreateError;
use iceoryx2::service::port_factory::request_response::PortFactory;
use ipc_types::{Inject, InjectReply, PROTOCOL_VERSION};

use crate::disturbance::Disturbance;

/// Injectors connected at once; another waits until one of them is done.
pub const MAX_INJECTORS: usize = 32;

type Factory<S> = PortFactory<S, Inject, (), InjectReply, ()>;

/// The service's settings, the same on both sides (on open they are minimum requirements):
/// one plant, one request in flight per injector, its one answer.
fn builder<S: Service>(
    node: &Node<S>,
    name: &ServiceName,
) -> iceoryx2::service::builder::request_response::Builder<Inject, (), InjectReply, (), S> {
    node.service_builder(name)
        .request_response::<Inject, InjectReply>()
        .max_servers(1)
        .max_clients(MAX_INJECTORS)
        .max_nodes(MAX_INJECTORS + 1)
        .max_active_requests_per_client(1)
        .max_response_buffer_size(1)
        // An injector that gave up is not answered, nor is its injection applied.
        .enable_fire_and_forget_requests(false)
}

/// The plant's side: answers each request with what `answer` says.
pub trait InjectServer {
    /// Takes every request that arrived since the last call.
    fn serve(&mut self, answer: &mut dyn FnMut(&Inject) -> InjectReply) -> Result<(), String>;
}

/// [`InjectServer`] over iceoryx2.
pub struct IoxInjectServer<S: Service> {
    server: Server<S, Inject, (), InjectReply, ()>,
    _service: Factory<S>,
}

impl<S: Service> IoxInjectServer<S> {
    /// Creates run's injection service `name` and serves it.
    pub fn create(node: &Node<S>, name: &str) -> Result<Self, String> {
        let io = |e: &dyn Debug| format!("{name}: {e:?}");
        let service_name = ServiceName::new(name).map_err(|e| io(&e))?;
        let service = builder(node, &service_name)
            .open_or_create()
            .map_err(|e| io(&e))?;
        let server = service.server_builder().create().map_err(|e| io(&e))?;
        Ok(IoxInjectServer {
            server,
            _service: service,
        })
    }
}

impl<S: Service> InjectServer for IoxInjectServer<S> {
    fn serve(&mut self, answer: &mut dyn FnMut(&Inject) -> InjectReply) -> Result<(), String> {
        while let Some(request) = self
            .server
            .receive()
            .map_err(|e| format!("receiving an injection: {e:?}"))?
        {
            let reply = answer(&request);
            // An injector that left meanwhile misses its answer; the run goes on.
            let _ = request.send_copy(reply);
        }
        Ok(())
    }
}

/// A run that refuses every injection looks for them at every this many rendezvous.
const CLOSED_POLL_EVERY: u64 = 4;

/// The plant's end of the injection service.
pub struct InjectPorts {
    pub server: Box<dyn InjectServer>,
    /// Why this run refuses every injection (`run.allow_inject = false`, a plant without a
    /// body); `None` when it takes them.
    pub closed: Option<String>,
}

impl InjectPorts {
    /// Answers every injection that arrived, handing each valid one (for a run of `legs`
    /// legs) to `apply`, which applies it or says why not, at rendezvous number `rendezvous`
    /// (at `t_ns`).
    pub fn take(
        &mut self,
        legs: usize,
        (t_ns, rendezvous): (u64, u64),
        mut apply: impl FnMut(Disturbance) -> Result<(), String>,
    ) {
        let closed = self.closed.as_deref();
        // A refusal need not be prompt: a closed run looks seldom (its lockstep may be fast).
        if closed.is_some() && !rendezvous.is_multiple_of(CLOSED_POLL_EVERY) {
            return;
        }
        let served = self.server.serve(&mut |m| {
            let taken = match closed {
                Some(why) => Err(why.to_owned()),
                None => checked(m, legs).and_then(|d| {
                    apply(d).map_err(|e| format!("refused the {} injection: {e}", d.kind()))
                }),
            };
            match taken {
                Ok(()) => InjectReply::applied(m.id, t_ns, rendezvous),
                Err(e) => {
                    tracing::warn!("refused injection {}: {e}", m.id);
                    InjectReply::refused(m.id, t_ns, rendezvous, &e)
                }
            }
        });
        if let Err(e) = served {
            tracing::warn!("{e}");
        }
    }
}

/// The disturbance `m` asks for, valid for a run of `legs` legs, or why not (a sentence
/// following the run's name).
fn checked(m: &Inject, legs: usize) -> Result<Disturbance, String> {
    let d = Disturbance::from_inject(m).map_err(|e| format!("refused the injection: {e}"))?;
    d.validate("", legs).map_err(|e| {
        format!(
            "refused the {} injection: {e} (the run has {legs} legs); nothing was applied",
            d.kind()
        )
    })?;
    Ok(d)
}

/// How long an injector waits.
#[derive(Debug, Clone, Copy)]
pub struct Waits {
    /// For the run's service to appear (a run just started).
    pub appear: Duration,
    /// For the plant's answer, and for a free place among [`MAX_INJECTORS`].
    pub answer: Duration,
}

/// Why an injector heard no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InjectError {
    #[error("no injection service appeared within {0:?}")]
    Absent(Duration),
    #[error("the run's injection service is not accessible to this user")]
    NotAccessible,
    #[error(
        "the run's plant speaks another injection protocol than this piezogait (protocol \
         version {PROTOCOL_VERSION}): inject with the piezogait that started it"
    )]
    OtherProtocol,
    #[error("{MAX_INJECTORS} other injectors were connected for all of {0:?}")]
    Busy(Duration),
    #[error("the run ended before its plant took the injection; nothing was applied")]
    Ended,
    #[error("the plant did not answer within {0:?}")]
    NoAnswer(Duration),
    #[error(
        "the plant's answer speaks protocol version {theirs} (this piezogait speaks {PROTOCOL_VERSION})"
    )]
    ReplyProtocol { theirs: u32 },
    #[error("{0}")]
    Io(String),
}

/// Sends `m` to the injection service `name` and waits for the plant's answer to it.
pub fn request<S: Service>(
    node: &Node<S>,
    name: &str,
    m: Inject,
    waits: Waits,
) -> Result<InjectReply, InjectError> {
    let service_name = ServiceName::new(name).map_err(|e| InjectError::Io(format!("{e:?}")))?;
    let service = open(node, &service_name, waits)?;
    let client = connect(&service, waits.answer)?;
    let pending = client
        .send_copy(m)
        .map_err(|e| InjectError::Io(format!("sending the injection: {e:?}")))?;
    let start = Instant::now();
    loop {
        match pending.receive() {
            Ok(Some(r)) if r.id == m.id => {
                if r.header.protocol != PROTOCOL_VERSION {
                    return Err(InjectError::ReplyProtocol {
                        theirs: r.header.protocol,
                    });
                }
                return Ok(*r);
            }
            Ok(_) => {}
            Err(e) => return Err(InjectError::Io(format!("receiving the answer: {e:?}"))),
        }
        if !pending.is_connected() {
            return Err(InjectError::Ended);
        }
        if start.elapsed() > waits.answer {
            return Err(InjectError::NoAnswer(waits.answer));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Opens the service, waiting `waits.appear` for it to exist and `waits.answer` for a place
/// among its nodes.
fn open<S: Service>(
    node: &Node<S>,
    name: &ServiceName,
    waits: Waits,
) -> Result<Factory<S>, InjectError> {
    use RequestResponseOpenError as E;
    let start = Instant::now();
    loop {
        let e = match builder(node, name).open() {
            Ok(s) => return Ok(s),
            Err(e) => e,
        };
        let waited = start.elapsed();
        match e {
            E::DoesNotExist | E::IsMarkedForDestruction | E::HangsInCreation => {
                if waited > waits.appear {
                    return Err(InjectError::Absent(waits.appear));
                }
            }
            E::ExceedsMaxNumberOfNodes => {
                if waited > waits.answer {
                    return Err(InjectError::Busy(waits.answer));
                }
            }
            E::InsufficientPermissions => return Err(InjectError::NotAccessible),
            E::IncompatibleRequestOrResponseType | E::IncompatibleMessagingPattern => {
                return Err(InjectError::OtherProtocol);
            }
            e => {
                return Err(InjectError::Io(format!(
                    "opening the injection service: {e:?}"
                )));
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// This injector's client, waiting up to `wait` for a place among [`MAX_INJECTORS`].
fn connect<S: Service>(
    service: &Factory<S>,
    wait: Duration,
) -> Result<Client<S, Inject, (), InjectReply, ()>, InjectError> {
    let start = Instant::now();
    loop {
        match service.client_builder().create() {
            Ok(c) => return Ok(c),
            Err(ClientCreateError::ExceedsMaxSupportedClients) if start.elapsed() <= wait => {}
            Err(ClientCreateError::ExceedsMaxSupportedClients) => {
                return Err(InjectError::Busy(wait));
            }
            Err(e) => return Err(InjectError::Io(format!("connecting: {e:?}"))),
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disturbance::kinds::friction::Friction;
    use crate::disturbance::kinds::joint::Joint;
    use crate::disturbance::kinds::payload::Payload;
    use iceoryx2::prelude::local;

    fn node(name: &str) -> Node<local::Service> {
        NodeBuilder::new()
            .name(&NodeName::new(name).unwrap())
            .create::<local::Service>()
            .unwrap()
    }

    fn ports(name: &str, n: &Node<local::Service>, closed: Option<&str>) -> InjectPorts {
        InjectPorts {
            server: Box::new(IoxInjectServer::create(n, name).unwrap()),
            closed: closed.map(str::to_owned),
        }
    }

    const WAITS: Waits = Waits {
        appear: Duration::from_millis(200),
        answer: Duration::from_secs(5),
    };

    /// Each of several injectors in flight at once hears its own answer: the valid ones
    /// where they landed, the leg out of range why.
    #[test]
    fn each_injector_hears_its_own_answer() {
        let name = "piezogait/inject-unit-own/inject";
        let plant = node("plant");
        let mut p = ports(name, &plant, None);
        let mut applied = Vec::new();
        std::thread::scope(|s| {
            let injectors: Vec<_> = (0..6u64)
                .map(|i| {
                    s.spawn(move || {
                        let d = if i % 3 == 2 {
                            Disturbance::Joint(Joint {
                                leg: 9,
                                joint: 0,
                                stiffness: 1.0,
                                gain: 1.0,
                            })
                        } else {
                            Disturbance::Friction(Friction {
                                value: 0.1 * i as f64,
                            })
                        };
                        let mut m = d.to_inject(100 + i);
                        m.header.protocol = PROTOCOL_VERSION;
                        request(&node(&format!("inj{i}")), name, m, WAITS)
                    })
                })
                .collect();
            let mut t = 0;
            while !injectors.iter().all(|h| h.is_finished()) {
                t += 1_000;
                p.take(6, (t, t / 1_000), |d| {
                    applied.push(d);
                    Ok(())
                });
                std::thread::sleep(Duration::from_millis(1));
            }
            for (i, h) in injectors.into_iter().enumerate() {
                let r = h.join().unwrap().unwrap();
                assert_eq!(r.id, 100 + i as u64);
                if i % 3 == 2 {
                    assert_eq!(r.outcome(), Some(ipc_types::InjectOutcome::Refused));
                    assert!(r.reason().contains("leg: is 9") && r.reason().contains("has 6 legs"));
                } else {
                    assert_eq!(
                        r.outcome(),
                        Some(ipc_types::InjectOutcome::Applied),
                        "{}",
                        r.reason()
                    );
                    assert_eq!(r.header.t_ns / 1_000, r.rendezvous);
                }
            }
        });
        assert_eq!(applied.len(), 4);
    }

    #[test]
    fn a_closed_run_refuses_with_its_reason_and_applies_nothing() {
        let name = "piezogait/inject-unit-closed/inject";
        let plant = node("plant");
        let mut p = ports(name, &plant, Some("does not allow injection"));
        std::thread::scope(|s| {
            let h = s.spawn(|| {
                let mut m = Disturbance::Payload(Payload { value: 1e-5 }).to_inject(7);
                m.header.protocol = PROTOCOL_VERSION;
                request(&node("inj"), name, m, WAITS)
            });
            let mut rendezvous = 0;
            while !h.is_finished() {
                rendezvous += 1;
                p.take(6, (rendezvous * 5, rendezvous), |_| panic!("applied"));
                std::thread::sleep(Duration::from_micros(100));
            }
            let r = h.join().unwrap().unwrap();
            assert_eq!(
                (r.id, r.outcome()),
                (7, Some(ipc_types::InjectOutcome::Refused))
            );
            // Answered at the first rendezvous it looked at after the request.
            assert!(
                r.rendezvous.is_multiple_of(CLOSED_POLL_EVERY),
                "{}",
                r.rendezvous
            );
            assert_eq!(r.reason(), "does not allow injection");
        });
    }

    #[test]
    fn another_protocol_is_refused_by_version_and_a_missing_run_named_absent() {
        let name = "piezogait/inject-unit-proto/inject";
        let plant = node("plant");
        let mut p = ports(name, &plant, None);
        std::thread::scope(|s| {
            let h = s.spawn(|| {
                let mut m = Disturbance::Friction(Friction { value: 0.3 }).to_inject(1);
                m.header.protocol = 1;
                request(&node("inj"), name, m, WAITS)
            });
            while !h.is_finished() {
                p.take(6, (5, 1), |_| panic!("applied"));
                std::thread::sleep(Duration::from_millis(1));
            }
            let r = h.join().unwrap().unwrap();
            assert!(r.reason().contains("protocol version 1"), "{}", r.reason());
        });
        let m = Disturbance::Friction(Friction { value: 0.3 }).to_inject(1);
        let e = request(&node("inj"), "piezogait/inject-unit-none/inject", m, WAITS);
        assert_eq!(e.unwrap_err(), InjectError::Absent(WAITS.appear));
    }
}
