//! The buffers the forward and backward passes reuse between calls.

/// Buffers reused between calls so that prediction and training allocate
/// nothing once warm. One per thread; `Default` makes an empty one.
/// `T` is the precision of the model it serves
/// ([`Cnmp<T>`](crate::Cnmp)).
#[derive(Debug, Clone)]
pub struct Workspace<T = f64> {
    pub(crate) enc_in: Vec<T>,
    pub(crate) enc: Vec<Vec<T>>,
    /// The activation's derivative at each hidden encoder layer (kept by
    /// a training step's forward pass for a smooth activation).
    pub(crate) enc_d: Vec<Vec<T>>,
    pub(crate) rep: Vec<T>,
    pub(crate) q_in: Vec<T>,
    pub(crate) rep_proj: Vec<T>,
    pub(crate) dec: Vec<Vec<T>>,
    /// The same for the decoder.
    pub(crate) dec_d: Vec<Vec<T>>,
    pub(crate) set_of_query: Vec<usize>,
    /// A prediction's distinct observations: the encoder row of each
    /// observation, and the first observation of each row.
    pub(crate) obs_row: Vec<usize>,
    pub(crate) row_obs: Vec<usize>,
    pub(crate) d_a: Vec<T>,
    pub(crate) d_b: Vec<T>,
    pub(crate) d_rep: Vec<T>,
    /// Row-major copies of a layer's input (the few-row kernels').
    pub(crate) xt: Vec<T>,
    /// A row-major input gradient (the few-row kernels').
    pub(crate) dxt: Vec<T>,
    /// One layer's weight gradient, or one column of it.
    pub(crate) gw: Vec<T>,
    /// One layer's bias gradient.
    pub(crate) gb: Vec<T>,
}

impl<T> Default for Workspace<T> {
    fn default() -> Self {
        Workspace {
            enc_in: Vec::new(),
            enc: Vec::new(),
            enc_d: Vec::new(),
            rep: Vec::new(),
            q_in: Vec::new(),
            rep_proj: Vec::new(),
            dec: Vec::new(),
            dec_d: Vec::new(),
            set_of_query: Vec::new(),
            obs_row: Vec::new(),
            row_obs: Vec::new(),
            d_a: Vec::new(),
            d_b: Vec::new(),
            d_rep: Vec::new(),
            xt: Vec::new(),
            dxt: Vec::new(),
            gw: Vec::new(),
            gb: Vec::new(),
        }
    }
}
