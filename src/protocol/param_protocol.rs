//! PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET → PARAM_VALUE. Owned by the parameter
//! work; see issue 2 §4.
