//! Which network the node talks on: `ROS_DOMAIN_ID` and the localhost-only settings of
//! both ROS 2 conventions, read by veer (RustDDS reads neither).

use ros2_client::Context;
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use std::net::Ipv4Addr;

/// The largest domain id with the standard port mapping (ports stay below 65536).
pub const DOMAIN_ID_MAX: u16 = 232;

/// Where discovery and data go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Network {
    /// DDS domain, `ROS_DOMAIN_ID` (default 0).
    pub domain_id: u16,
    /// Only 127.0.0.1: `ROS_LOCALHOST_ONLY=1` (Humble) or
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (Jazzy; `OFF` is taken as `LOCALHOST`:
    /// veer has no static peers). Otherwise stock discovery on the machine's networks.
    pub localhost_only: bool,
}

impl Network {
    /// From the environment.
    ///
    /// # Errors
    /// A `ROS_DOMAIN_ID` that is not a number in 0..=232, or an unknown discovery range.
    pub fn from_env() -> Result<Network, String> {
        Network::from_vars(|k| std::env::var(k).ok())
    }

    /// From the variables `var` gives (for tests).
    ///
    /// # Errors
    /// As [`Network::from_env`].
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Network, String> {
        let domain_id = match var("ROS_DOMAIN_ID").as_deref().map(str::trim) {
            None | Some("") => 0,
            Some(s) => match s.parse::<u16>() {
                Ok(d) if d <= DOMAIN_ID_MAX => d,
                _ => {
                    return Err(format!(
                        "ROS_DOMAIN_ID: `{s}` is not a domain id (0 to {DOMAIN_ID_MAX})"
                    ));
                }
            },
        };
        let legacy = var("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1");
        let range = match var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .as_deref()
            .map(str::trim)
        {
            None | Some("") | Some("SUBNET") | Some("SYSTEM_DEFAULT") => false,
            Some("LOCALHOST") | Some("OFF") => true,
            Some(other) => {
                return Err(format!(
                    "ROS_AUTOMATIC_DISCOVERY_RANGE: `{other}` is not one of SUBNET, LOCALHOST, OFF, SYSTEM_DEFAULT"
                ));
            }
        };
        Ok(Network {
            domain_id,
            localhost_only: legacy || range,
        })
    }

    /// A ROS 2 context on this network.
    ///
    /// # Errors
    /// The middleware's, as text.
    pub fn context(&self) -> Result<Context, String> {
        let mut b = DomainParticipantBuilder::new(self.domain_id);
        if self.localhost_only {
            b = b.with_only_networks([Ipv4Addr::LOCALHOST]);
        }
        let dp = b.build().map_err(|e| format!("DDS participant: {e:?}"))?;
        Context::from_domain_participant(dp).map_err(|e| format!("ROS 2 context: {e:?}"))
    }

    /// In words, for the start-up line.
    pub fn describe(&self) -> String {
        format!(
            "ROS_DOMAIN_ID {}, {}",
            self.domain_id,
            if self.localhost_only {
                "localhost only"
            } else {
                "all networks"
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vars<'a>(kv: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| kv.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn both_localhost_conventions_and_the_domain_are_honoured() {
        let n = Network::from_vars(vars(&[])).unwrap();
        assert_eq!(
            n,
            Network {
                domain_id: 0,
                localhost_only: false
            }
        );
        let n = Network::from_vars(vars(&[
            ("ROS_DOMAIN_ID", "42"),
            ("ROS_LOCALHOST_ONLY", "1"),
        ]))
        .unwrap();
        assert_eq!(
            n,
            Network {
                domain_id: 42,
                localhost_only: true
            }
        );
        let n =
            Network::from_vars(vars(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")])).unwrap();
        assert!(n.localhost_only);
        let n = Network::from_vars(vars(&[("ROS_LOCALHOST_ONLY", "0")])).unwrap();
        assert!(!n.localhost_only);
    }

    #[test]
    fn bad_values_are_refused_by_name() {
        for (k, v) in [
            ("ROS_DOMAIN_ID", "233"),
            ("ROS_DOMAIN_ID", "x"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN"),
        ] {
            let e = Network::from_vars(vars(&[(k, v)])).unwrap_err();
            assert!(e.starts_with(k), "{e}");
        }
    }
}
