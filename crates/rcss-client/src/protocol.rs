//! The protocol's shared vocabulary: sides, play modes, the server's error codes and
//! parameter lists. Messages, commands, parameter mapping and errors all speak of these,
//! so they live here, in a leaf module that imports nothing else of the crate.
//!
//! [`Side`] is soccer-sim's: one type for the simulator, the task and the protocol.

use serde::{Deserialize, Serialize};

pub use soccer_sim::Side;

/// A play mode as the server names it (`before_kick_off`, `play_on`, `kick_off_l`, …).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PlayMode(pub String);

impl PlayMode {
    /// `play_on`.
    #[must_use]
    pub fn play_on() -> PlayMode {
        PlayMode("play_on".to_owned())
    }

    /// The mode's name.
    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// True for `play_on`.
    #[must_use]
    pub fn is_play_on(&self) -> bool {
        self.0 == "play_on"
    }
}

/// An error code of `(error CODE)`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum ServerErrorCode {
    /// `unknown_command`.
    UnknownCommand,
    /// `illegal_command_form`.
    IllegalCommandForm,
    /// `illegal_object_form`.
    IllegalObjectForm,
    /// `illegal_mode`.
    IllegalMode,
    /// `no_more_player_or_goalie_or_illegal_client_version`.
    NoMorePlayerOrGoalieOrIllegalClientVersion,
    /// `no_more_team_or_player_or_goalie`.
    NoMoreTeamOrPlayerOrGoalie,
    /// `reconnect`: a reconnect that the server could not match to a player.
    Reconnect,
    /// `already_have_offline_coach`: another trainer is connected (the server keeps the
    /// previous one until a message to it fails, which takes up to a few seconds after
    /// its program ended).
    AlreadyHaveOfflineCoach,
    /// `connected_offline_coach_without_coach_mode`: the server runs without
    /// `server::coach=true`.
    ConnectedOfflineCoachWithoutCoachMode,
    /// `illegal_client_version`.
    IllegalClientVersion,
    /// Any other code, as printed.
    Other(String),
}

impl ServerErrorCode {
    /// The code printed as `text`.
    #[must_use]
    pub fn from_code(text: &str) -> ServerErrorCode {
        match text {
            "unknown_command" => ServerErrorCode::UnknownCommand,
            "illegal_command_form" => ServerErrorCode::IllegalCommandForm,
            "illegal_object_form" => ServerErrorCode::IllegalObjectForm,
            "illegal_mode" => ServerErrorCode::IllegalMode,
            "no_more_player_or_goalie_or_illegal_client_version" => {
                ServerErrorCode::NoMorePlayerOrGoalieOrIllegalClientVersion
            }
            "no_more_team_or_player_or_goalie" => ServerErrorCode::NoMoreTeamOrPlayerOrGoalie,
            "reconnect" => ServerErrorCode::Reconnect,
            "already_have_offline_coach" => ServerErrorCode::AlreadyHaveOfflineCoach,
            "connected_offline_coach_without_coach_mode" => {
                ServerErrorCode::ConnectedOfflineCoachWithoutCoachMode
            }
            "illegal_client_version" => ServerErrorCode::IllegalClientVersion,
            other => ServerErrorCode::Other(other.to_owned()),
        }
    }

    /// The code as the server prints it.
    #[must_use]
    pub fn as_str(&self) -> &str {
        match self {
            ServerErrorCode::UnknownCommand => "unknown_command",
            ServerErrorCode::IllegalCommandForm => "illegal_command_form",
            ServerErrorCode::IllegalObjectForm => "illegal_object_form",
            ServerErrorCode::IllegalMode => "illegal_mode",
            ServerErrorCode::NoMorePlayerOrGoalieOrIllegalClientVersion => {
                "no_more_player_or_goalie_or_illegal_client_version"
            }
            ServerErrorCode::NoMoreTeamOrPlayerOrGoalie => "no_more_team_or_player_or_goalie",
            ServerErrorCode::Reconnect => "reconnect",
            ServerErrorCode::AlreadyHaveOfflineCoach => "already_have_offline_coach",
            ServerErrorCode::ConnectedOfflineCoachWithoutCoachMode => {
                "connected_offline_coach_without_coach_mode"
            }
            ServerErrorCode::IllegalClientVersion => "illegal_client_version",
            ServerErrorCode::Other(s) => s,
        }
    }

    /// True for a refusal that goes away by itself within seconds, so that an init is
    /// worth retrying: `already_have_offline_coach` (the server drops a trainer whose
    /// program ended at its next failed message).
    #[must_use]
    pub fn is_transient(&self) -> bool {
        matches!(self, ServerErrorCode::AlreadyHaveOfflineCoach)
    }

    /// What to do about this refusal of an init, when the code says it.
    #[must_use]
    pub fn hint(&self) -> Option<&'static str> {
        Some(match self {
            ServerErrorCode::AlreadyHaveOfflineCoach => {
                "another trainer (offline coach) is connected to this server: stop the other \
                 program that uses it, or restart rcssserver"
            }
            ServerErrorCode::ConnectedOfflineCoachWithoutCoachMode => {
                "start rcssserver with server::coach=true (the trainer needs coach mode)"
            }
            ServerErrorCode::NoMoreTeamOrPlayerOrGoalie => {
                "the server has no room for this player: its two teams have other names, or \
                 this team has used all 11 uniform numbers (rcssserver hands out each number \
                 once and keeps it after the player leaves); restart rcssserver, or use the \
                 team names it already has"
            }
            ServerErrorCode::NoMorePlayerOrGoalieOrIllegalClientVersion => {
                "the server did not accept the protocol version or has no room for another \
                 player: use protocol version 14 (or 9), or restart rcssserver if its teams \
                 are full"
            }
            ServerErrorCode::IllegalClientVersion => "use protocol version 14 (or 9)",
            _ => return None,
        })
    }
}

impl std::fmt::Display for ServerErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One parameter value as printed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ParamValue {
    /// A number (booleans are printed as 0 / 1).
    Number(f64),
    /// A string (`"."`) or a non-numeric atom.
    Text(String),
}

/// The `(name value)` pairs of a `server_param`, `player_param` or `player_type`, in the
/// server's order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ParamList {
    entries: Vec<(String, ParamValue)>,
}

impl ParamList {
    /// Wraps pairs.
    #[must_use]
    pub fn new(entries: Vec<(String, ParamValue)>) -> ParamList {
        ParamList { entries }
    }

    /// The value of `name` (the first one if printed twice).
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.entries.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// The numeric value of `name`.
    #[must_use]
    pub fn number(&self, name: &str) -> Option<f64> {
        match self.get(name) {
            Some(ParamValue::Number(v)) => Some(*v),
            _ => None,
        }
    }

    /// A 0/1 parameter as a bool (any non-zero number is true).
    #[must_use]
    pub fn flag(&self, name: &str) -> Option<bool> {
        self.number(name).map(|v| v != 0.0)
    }

    /// Number of pairs.
    #[must_use]
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when there are no pairs.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The pairs in the server's order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParamValue)> {
        self.entries.iter().map(|(n, v)| (n.as_str(), v))
    }
}

/// `(player_type (id N) (name value) …)`: one heterogeneous player type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlayerTypeParams {
    /// Type id (0 = the default type).
    pub id: u32,
    /// The other fields, in the server's order (14 in version 14, 11 in version 9).
    pub params: ParamList,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_codes_round_trip_and_unknown_ones_are_kept() {
        for text in [
            "unknown_command",
            "illegal_command_form",
            "illegal_object_form",
            "illegal_mode",
            "no_more_player_or_goalie_or_illegal_client_version",
            "no_more_team_or_player_or_goalie",
            "reconnect",
            "already_have_offline_coach",
            "connected_offline_coach_without_coach_mode",
            "illegal_client_version",
            "something_new",
        ] {
            let code = ServerErrorCode::from_code(text);
            assert_eq!(code.as_str(), text);
            assert_eq!(
                matches!(code, ServerErrorCode::Other(_)),
                text == "something_new"
            );
        }
        assert!(ServerErrorCode::AlreadyHaveOfflineCoach.is_transient());
        assert!(!ServerErrorCode::NoMoreTeamOrPlayerOrGoalie.is_transient());
        let coach = ServerErrorCode::ConnectedOfflineCoachWithoutCoachMode.hint();
        assert!(coach.is_some_and(|h| h.contains("server::coach=true")));
        assert_eq!(ServerErrorCode::IllegalMode.hint(), None);
    }
}
