//! Front-end drivers, each generic over an embedded-hal 1.0 [`embedded_hal::spi::SpiDevice`] (the bus plus its
//! chip select), in the style of eldruin's driver crates: `Error<E>` keeps the bus error, raw register values
//! have their own newtypes, register constants live in one place and cite the datasheet.

pub mod ads1118;
pub mod max31856;
