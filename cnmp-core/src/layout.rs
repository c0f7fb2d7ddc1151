//! Where each layer's weights and biases sit in the flat parameter vector.

use crate::config::CnmpConfig;

/// Shape and place of one linear layer in the flat parameter vector.
///
/// The weight is stored column-major as `fan_in x fan_out`, which is the same
/// memory as PyTorch's row-major `fan_out x fan_in` `Linear.weight`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LinearShape {
    pub(crate) fan_in: usize,
    pub(crate) fan_out: usize,
    pub(crate) w: usize,
    pub(crate) b: usize,
}

impl LinearShape {
    pub(crate) fn w_len(&self) -> usize {
        self.fan_in * self.fan_out
    }
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layout {
    pub(crate) encoder: Vec<LinearShape>,
    pub(crate) decoder: Vec<LinearShape>,
    pub(crate) total: usize,
}

impl Layout {
    pub(crate) fn total_for(c: &CnmpConfig) -> usize {
        Self::new(c).total
    }

    pub(crate) fn new(c: &CnmpConfig) -> Self {
        let mut off = 0;
        let mut stack = |sizes: Vec<usize>| {
            sizes
                .windows(2)
                .map(|w| {
                    let s = LinearShape {
                        fan_in: w[0],
                        fan_out: w[1],
                        w: off,
                        b: off + w[0] * w[1],
                    };
                    off += w[0] * w[1] + w[1];
                    s
                })
                .collect::<Vec<_>>()
        };
        let enc = [
            vec![c.encoder_input()],
            c.encoder_hidden.clone(),
            vec![c.representation],
        ]
        .concat();
        let dec = [
            vec![c.representation + c.query_input()],
            c.decoder_hidden.clone(),
            vec![2 * c.d_y],
        ]
        .concat();
        let encoder = stack(enc);
        let decoder = stack(dec);
        Layout {
            encoder,
            decoder,
            total: off,
        }
    }
}
