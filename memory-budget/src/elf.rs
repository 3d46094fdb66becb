//! Just enough of ELF32 (little-endian) to list a firmware's sections.

/// One section header.
#[derive(Clone, Debug)]
pub struct Section {
    /// Name from the section-name string table.
    pub name: String,
    /// `sh_type` (1 PROGBITS, 8 NOBITS, ...).
    pub kind: u32,
    /// `sh_flags` (0x1 WRITE, 0x2 ALLOC, 0x4 EXECINSTR).
    pub flags: u32,
    /// Size in bytes.
    pub size: u32,
}

/// `SHT_NOBITS`.
pub const SHT_NOBITS: u32 = 8;
/// `SHF_WRITE`.
pub const SHF_WRITE: u32 = 0x1;
/// `SHF_ALLOC`.
pub const SHF_ALLOC: u32 = 0x2;
/// `SHF_EXECINSTR`.
pub const SHF_EXECINSTR: u32 = 0x4;

fn u16_at(b: &[u8], o: usize) -> Result<u16, String> {
    b.get(o..o + 2)
        .map(|s| u16::from_le_bytes([s[0], s[1]]))
        .ok_or_else(|| format!("ELF truncated at {o}"))
}

fn u32_at(b: &[u8], o: usize) -> Result<u32, String> {
    b.get(o..o + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        .ok_or_else(|| format!("ELF truncated at {o}"))
}

/// The section headers of a 32-bit little-endian ELF file.
pub fn sections(b: &[u8]) -> Result<Vec<Section>, String> {
    if b.get(..4) != Some(b"\x7fELF".as_slice()) {
        return Err("not an ELF file".into());
    }
    if b.get(4) != Some(&1) || b.get(5) != Some(&1) {
        return Err("not a 32-bit little-endian ELF file".into());
    }
    let shoff = u32_at(b, 0x20)? as usize;
    let shentsize = usize::from(u16_at(b, 0x2E)?);
    let shnum = usize::from(u16_at(b, 0x30)?);
    let shstrndx = usize::from(u16_at(b, 0x32)?);
    let hdr = |i: usize| shoff + i * shentsize;
    let strtab_off = u32_at(b, hdr(shstrndx) + 0x10)? as usize;
    let mut out = Vec::with_capacity(shnum);
    for i in 0..shnum {
        let h = hdr(i);
        let name_off = u32_at(b, h)? as usize;
        let name_bytes = b.get(strtab_off + name_off..).unwrap_or(&[]);
        let end = name_bytes
            .iter()
            .position(|&c| c == 0)
            .unwrap_or(name_bytes.len());
        out.push(Section {
            name: String::from_utf8_lossy(&name_bytes[..end]).into_owned(),
            kind: u32_at(b, h + 4)?,
            flags: u32_at(b, h + 8)?,
            size: u32_at(b, h + 20)?,
        });
    }
    Ok(out)
}

/// Section sizes grouped as the budget counts them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Groups {
    /// Code: `.vector_table`, `.text`, `.init`, `.trap` and every other executable section.
    pub text: u64,
    /// Read-only data.
    pub rodata: u64,
    /// Initialised data (in RAM, with a load image in flash).
    pub data: u64,
    /// Zero-initialised and uninitialised data (`.bss`, `.uninit`, a non-empty `.heap`).
    pub bss: u64,
}

impl Groups {
    /// Flash: code, read-only data and the load image of `.data`.
    pub fn flash(&self) -> u64 {
        self.text + self.rodata + self.data
    }

    /// Static RAM: `.data` and `.bss`.
    pub fn static_ram(&self) -> u64 {
        self.data + self.bss
    }
}

/// Groups the allocated sections. riscv-rt's `.stack` (a NOLOAD reservation of all remaining
/// RAM) and its `.text.dummy` address marker are left out: the stack is counted by its measured
/// high-water mark instead.
pub fn group(sections: &[Section]) -> Groups {
    let mut g = Groups::default();
    for s in sections {
        if s.flags & SHF_ALLOC == 0 || s.size == 0 {
            continue;
        }
        let size = u64::from(s.size);
        match s.name.as_str() {
            ".stack" | ".text.dummy" => {}
            ".vector_table" => g.text += size,
            _ if s.kind == SHT_NOBITS => g.bss += size,
            _ if s.flags & SHF_EXECINSTR != 0 => g.text += size,
            _ if s.flags & SHF_WRITE != 0 => g.data += size,
            _ => g.rodata += size,
        }
    }
    g
}
