//! A histogram `Summary` to and from its wire form (`hilo_wire::messages::SummaryWire`),
//! field by field.

use hilo_wire::messages::SummaryWire;

use crate::histogram::Summary;

impl From<Summary> for SummaryWire {
    fn from(s: Summary) -> Self {
        SummaryWire {
            p50: s.p50,
            p90: s.p90,
            p99: s.p99,
            p999: s.p999,
            p9999: s.p9999,
            max: s.max,
            count: s.count,
        }
    }
}

impl From<SummaryWire> for Summary {
    fn from(s: SummaryWire) -> Self {
        Summary {
            p50: s.p50,
            p90: s.p90,
            p99: s.p99,
            p999: s.p999,
            p9999: s.p9999,
            max: s.max,
            count: s.count,
        }
    }
}
