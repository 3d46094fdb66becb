//! Just enough of ELF (little-endian, 32-bit and 64-bit) to list a firmware's sections.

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
    pub size: u64,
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

fn u64_at(b: &[u8], o: usize) -> Result<u64, String> {
    let lo = u64::from(u32_at(b, o)?);
    let hi = u64::from(u32_at(b, o + 4)?);
    Ok(lo | (hi << 32))
}

fn offset(v: u64) -> Result<usize, String> {
    usize::try_from(v).map_err(|_| format!("ELF offset {v} does not fit this host"))
}

/// Where the fields this tool reads sit in the header and in a section header, for one ELF
/// class (32-bit for Cortex-M and RV32, 64-bit for RV64).
struct Layout {
    /// `e_shoff`, `e_shentsize`, `e_shnum`, `e_shstrndx`.
    shoff: usize,
    shentsize: usize,
    shnum: usize,
    shstrndx: usize,
    /// `sh_flags`, `sh_offset`, `sh_size` within a section header (`sh_name` at 0, `sh_type`
    /// at 4 in both classes).
    flags: usize,
    sh_offset: usize,
    size: usize,
    /// Whether addresses, offsets and sizes are 64-bit words.
    wide: bool,
}

const ELF32: Layout = Layout {
    shoff: 0x20,
    shentsize: 0x2E,
    shnum: 0x30,
    shstrndx: 0x32,
    flags: 0x08,
    sh_offset: 0x10,
    size: 0x14,
    wide: false,
};

const ELF64: Layout = Layout {
    shoff: 0x28,
    shentsize: 0x3A,
    shnum: 0x3C,
    shstrndx: 0x3E,
    flags: 0x08,
    sh_offset: 0x18,
    size: 0x20,
    wide: true,
};

impl Layout {
    fn word(&self, b: &[u8], o: usize) -> Result<u64, String> {
        if self.wide {
            u64_at(b, o)
        } else {
            u32_at(b, o).map(u64::from)
        }
    }
}

/// The section headers of a little-endian ELF file, 32-bit (Cortex-M, RV32) or 64-bit (RV64).
pub fn sections(b: &[u8]) -> Result<Vec<Section>, String> {
    if b.get(..4) != Some(b"\x7fELF".as_slice()) {
        return Err("not an ELF file".into());
    }
    if b.get(5) != Some(&1) {
        return Err("not a little-endian ELF file".into());
    }
    let l = match b.get(4) {
        Some(1) => &ELF32,
        Some(2) => &ELF64,
        _ => return Err("not a 32-bit or 64-bit ELF file".into()),
    };
    let shoff = offset(l.word(b, l.shoff)?)?;
    let shentsize = usize::from(u16_at(b, l.shentsize)?);
    let shnum = usize::from(u16_at(b, l.shnum)?);
    let shstrndx = usize::from(u16_at(b, l.shstrndx)?);
    let hdr = |i: usize| shoff + i * shentsize;
    let strtab_off = offset(l.word(b, hdr(shstrndx) + l.sh_offset)?)?;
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
            // The flags this tool tests are all in the low word.
            flags: u32_at(b, h + l.flags)?,
            size: l.word(b, h + l.size)?,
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
        let size = s.size;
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A minimal ELF of `class` (1: 32-bit, 2: 64-bit): the null section, `.text` of 0x1234
    /// bytes (ALLOC | EXECINSTR) and the name table.
    fn tiny(class: u8) -> Vec<u8> {
        let l = if class == 1 { &ELF32 } else { &ELF64 };
        let names = b"\0.text\0.shstrtab\0";
        let ehsize = if class == 1 { 0x34 } else { 0x40 };
        let shentsize: usize = if class == 1 { 0x28 } else { 0x40 };
        let strtab_at = ehsize;
        let shoff = strtab_at + names.len();
        let mut b = vec![0u8; shoff + 3 * shentsize];
        b[..4].copy_from_slice(b"\x7fELF");
        b[4] = class;
        b[5] = 1;
        let put = |b: &mut Vec<u8>, at: usize, v: u64, wide: bool| {
            let n = if wide { 8 } else { 4 };
            b[at..at + n].copy_from_slice(&v.to_le_bytes()[..n]);
        };
        put(&mut b, l.shoff, shoff as u64, l.wide);
        b[l.shentsize..l.shentsize + 2].copy_from_slice(&(shentsize as u16).to_le_bytes());
        b[l.shnum..l.shnum + 2].copy_from_slice(&3u16.to_le_bytes());
        b[l.shstrndx..l.shstrndx + 2].copy_from_slice(&2u16.to_le_bytes());
        b[strtab_at..strtab_at + names.len()].copy_from_slice(names);
        let text = shoff + shentsize;
        put(&mut b, text, 1, false);
        put(&mut b, text + 4, 1, false);
        put(
            &mut b,
            text + l.flags,
            u64::from(SHF_ALLOC | SHF_EXECINSTR),
            false,
        );
        put(&mut b, text + l.size, 0x1234, l.wide);
        let str = shoff + 2 * shentsize;
        put(&mut b, str, 7, false);
        put(&mut b, str + 4, 3, false);
        put(&mut b, str + l.sh_offset, strtab_at as u64, l.wide);
        put(&mut b, str + l.size, names.len() as u64, l.wide);
        b
    }

    #[test]
    fn both_elf_classes_list_their_sections() {
        for class in [1, 2] {
            let s = sections(&tiny(class)).unwrap();
            let names: Vec<&str> = s.iter().map(|s| s.name.as_str()).collect();
            assert_eq!(names, ["", ".text", ".shstrtab"], "class {class}");
            assert_eq!(group(&s).text, 0x1234, "class {class}");
        }
    }

    #[test]
    fn other_files_are_refused_with_what_they_are() {
        assert_eq!(sections(b"MZ\0\0").unwrap_err(), "not an ELF file");
        let mut b = tiny(2);
        b[4] = 3;
        assert_eq!(sections(&b).unwrap_err(), "not a 32-bit or 64-bit ELF file");
        b[4] = 1;
        b[5] = 2;
        assert_eq!(sections(&b).unwrap_err(), "not a little-endian ELF file");
    }
}
