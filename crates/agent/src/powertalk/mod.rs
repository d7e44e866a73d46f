//! Power talk: bits sent over the DC bus by deviating the droop reference.

pub mod dimensioning;
