//! Which side of the loop a gateway stands beside.

/// The local role a gateway serves; it stands in for the other one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Role {
    Plant,
    Controller,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
        }
    }

    /// The role across the link, whose name the gateway's presence node takes locally.
    pub fn remote(self) -> Role {
        match self {
            Role::Plant => Role::Controller,
            Role::Controller => Role::Plant,
        }
    }
}
